// The three.js loader in Node (three runs headless for geometry; fetch is Node's): stages as a served file arrives,
// geometry attributes as the decoder gives them, the normal map as a texture.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { createServer } from 'node:http';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { GIMLoader } from '../three.js';
import { decode, hashLine } from '../index.js';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../../..');
const bytes = readFileSync(path.join(root, 'corpus', 'sphere-257.gim'));

test('GIMLoader.stream yields a better geometry per segment, the last one the whole decode', async () => {
  // Serves the file in 4 KB writes, so segments arrive one after another.
  const server = createServer(async (req, res) => {
    res.writeHead(200, { 'Content-Length': bytes.length });
    for (let i = 0; i < bytes.length; i += 4096) {
      res.write(bytes.subarray(i, i + 4096));
      await new Promise((r) => setTimeout(r, 2));
    }
    res.end();
  });
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  try {
    const loader = new GIMLoader();
    const stages = [];
    for await (const s of loader.stream(`http://127.0.0.1:${server.address().port}/sphere.gim`)) stages.push(s);
    assert.ok(stages.length >= 3, `${stages.length} stages`);
    const last = stages.at(-1);
    assert.equal(last.complete, true);
    assert.equal(last.total, bytes.length);
    const g = last.geometry;
    assert.equal(g.getAttribute('position').count, 257 * 257);
    assert.equal(g.getAttribute('tangent').itemSize, 4);
    assert.equal(g.getIndex().count, 6 * 256 * 256);
    assert.equal(last.normalMap.image.width, 512);
    assert.equal(hashLine(last.mesh), hashLine(await decode(bytes)));
    const level = await new GIMLoader().setLevel(2).setNormalMap(false).parse(bytes);
    assert.equal(level.geometry.getAttribute('position').count, 65 * 65);
    assert.equal(level.normalMap, null);
  } finally {
    server.close();
  }
});

test('GIMLoader.load reports an HTTP error through onError', async () => {
  const server = createServer((req, res) => res.writeHead(404).end());
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  try {
    const err = await new Promise((resolve) => new GIMLoader().load(`http://127.0.0.1:${server.address().port}/x.gim`, () => resolve(null), undefined, resolve));
    assert.match(String(err), /404/);
  } finally {
    server.close();
  }
});
