// A three.js loader for .gim files: fetches with a ReadableStream and yields a better BufferGeometry each time a
// segment of the file arrives, with the normal map as a tangent-space `normalMap` texture (as gimcodec's .glb output).
import {
  BufferAttribute, BufferGeometry, ClampToEdgeWrapping, DataTexture, LinearFilter, LinearMipmapLinearFilter, Loader,
  RGBAFormat, UnsignedByteType,
} from 'three';
import { GimDecoder } from './index.js';

/** A BufferGeometry of a decoded mesh: position, normal, uv (and tangent with a normal map), index. */
export function toGeometry(mesh) {
  const g = new BufferGeometry();
  g.setAttribute('position', new BufferAttribute(mesh.positions, 3));
  g.setAttribute('normal', new BufferAttribute(mesh.normals, 3));
  g.setAttribute('uv', new BufferAttribute(mesh.uvs, 2));
  if (mesh.tangents && mesh.tangents.length) g.setAttribute('tangent', new BufferAttribute(mesh.tangents, 4));
  g.setIndex(new BufferAttribute(mesh.indices, 1));
  g.computeBoundingBox();
  g.computeBoundingSphere();
  return g;
}

/** The tangent-space normal map of a decoded mesh as a texture (null without one). */
export function toNormalTexture(mesh) {
  if (!mesh.normalMap) return null;
  const m = mesh.normalMapSize;
  const t = new DataTexture(mesh.normalMap, m, m, RGBAFormat, UnsignedByteType);
  // Row 0 of the map is at v = 0, as the texture coordinates are written (glTF's convention, no flip).
  t.flipY = false;
  t.wrapS = t.wrapT = ClampToEdgeWrapping;
  t.magFilter = LinearFilter;
  t.minFilter = LinearMipmapLinearFilter;
  t.generateMipmaps = true;
  t.needsUpdate = true;
  return t;
}

export class GIMLoader extends Loader {
  constructor(manager) {
    super(manager);
    this.decoderOptions = { level: 0, useWorker: false, normalMap: true };
  }

  /** Mip level to build (0: full resolution). */
  setLevel(level) { this.decoderOptions.level = level; return this; }

  /** Decode in a Web Worker, off the main thread. */
  setUseWorker(on) { this.decoderOptions.useWorker = !!on; return this; }

  /** Decode the normal map (default) or not. */
  setNormalMap(on) { this.decoderOptions.normalMap = !!on; return this; }

  /** Other decoder options: maxN, maxMemoryMiB, strict, wasm (where the module is). */
  setDecoderOptions(opts) { Object.assign(this.decoderOptions, opts); return this; }

  /**
   * Streams `url` (or a Response): an async iterator of stages { geometry, normalMap, mesh, decoder, bytes, total, complete }, one
   * each time a segment arrives and a last one when a cut file ends. `decoder` stays open until the iteration ends
   * (with `keepOpen`, until you call its `close()`), so `decoder.current(k)` can build other mip levels of the same
   * bytes; each stage's geometry is new (dispose the ones you drop).
   */
  async* stream(url, { signal, keepOpen = false } = {}) {
    // A Response may be passed instead of a URL (a file the user dropped, a throttled stream).
    const response = url instanceof Response ? url
      : await fetch(this.manager.resolveURL(this.path + url), { signal, headers: this.requestHeader });
    if (!response.ok) throw new Error(`${url}: HTTP ${response.status} ${response.statusText}`);
    const total = Number(response.headers.get('Content-Length')) || 0;
    const opts = this.decoderOptions;
    const decoder = await GimDecoder.create(opts);
    const stage = async (bytes, complete) => {
      const mesh = await decoder.current(opts.level);
      return { geometry: toGeometry(mesh), normalMap: toNormalTexture(mesh), mesh, decoder, bytes, total, complete };
    };
    try {
      const reader = response.body.getReader();
      let bytes = 0;
      let status = 'more';
      for (;;) {
        const { done, value } = await reader.read();
        if (done) break;
        bytes += value.byteLength;
        status = await decoder.feed(value);
        if (status === 'better' || status === 'complete') yield await stage(bytes, status === 'complete');
      }
      if (status !== 'complete') {
        // A cut file: what its bytes give (unless strict, which throws).
        await decoder.finish();
        yield await stage(bytes, false);
      }
    } finally {
      if (!keepOpen) decoder.close();
    }
  }

  /** three.js style: `onLoad` gets the last stage, `onProgress` every stage (including the last). */
  load(url, onLoad, onProgress, onError) {
    (async () => {
      let last;
      for await (const s of this.stream(url)) {
        if (last) last.geometry.dispose();
        last = s;
        onProgress?.(s);
      }
      onLoad?.(last);
    })().catch((e) => {
      if (onError) onError(e);
      else console.error(e);
      this.manager.itemError(url);
    });
  }

  /** The whole file from bytes already in memory: one stage. */
  async parse(data) {
    const decoder = await GimDecoder.create(this.decoderOptions);
    try {
      await decoder.feed(data);
      await decoder.finish();
      const mesh = await decoder.current(this.decoderOptions.level);
      return { geometry: toGeometry(mesh), normalMap: toNormalTexture(mesh), mesh, bytes: data.byteLength, complete: true };
    } finally {
      decoder.close();
    }
  }
}
