// Compiled (not run) by `npm run typecheck`: the package's types as a three.js user would use them.
import { decode, GimDecoder, hashLine, type GimMesh } from '../index.js';
import { GIMLoader } from '../three.js';
import { Mesh, MeshStandardMaterial } from 'three';

export async function oneShot(bytes: Uint8Array): Promise<number> {
  const m: GimMesh = await decode(bytes, { level: 1, useWorker: true, maxN: 1025 });
  const first: number = m.positions[0];
  const normalMap: Uint8Array | null = m.normalMap;
  return first + (normalMap ? normalMap.length : 0) + hashLine(m).length;
}

export async function progressive(chunks: AsyncIterable<Uint8Array>): Promise<void> {
  const d = await GimDecoder.create({ strict: false, maxMemoryMiB: 64 });
  for await (const c of chunks) {
    if ((await d.feed(c)) === 'better') {
      const m = await d.current(0);
      if (m) console.log(m.n, m.indices.length);
    }
  }
  await d.finish();
  const h = await d.header();
  if (h) console.log(h.mipLevels, h.normalMapSize);
  d.close();
}

export async function withThree(mesh: Mesh<any, MeshStandardMaterial>): Promise<void> {
  const loader = new GIMLoader().setLevel(0).setUseWorker(true);
  for await (const stage of loader.stream('bunny.gim')) {
    mesh.geometry.dispose();
    mesh.geometry = stage.geometry;
    mesh.material.normalMap = stage.normalMap;
  }
  loader.load('bunny.gim', (s) => console.log(s.complete), (s) => console.log(s.bytes), (e) => console.error(e));
}
