// The decoder on the current thread: loads the WebAssembly module once (fetch in browsers and workers, the file
// system in Node) and turns the raw bindings' results into plain objects of typed arrays. Used by index.js on the main
// thread and by worker.js inside a Web Worker or a Node worker thread.
import init, { RawDecoder, decode as rawDecode, defaultLimits } from './wasm/gimcodec_wasm.js';

let ready;

const isNode = typeof process !== 'undefined' && !!process.versions?.node && typeof window === 'undefined';

/** Loads the module; `source` may be a URL, a Response, bytes or a WebAssembly.Module (default: beside this file). */
export function load(source) {
  if (!ready) {
    ready = (async () => {
      let src = source ?? new URL('./wasm/gimcodec_wasm_bg.wasm', import.meta.url);
      if (isNode && (src instanceof URL || typeof src === 'string')) {
        const { readFile } = await import('node:fs/promises');
        src = await readFile(src instanceof URL ? src : new URL(src, import.meta.url));
      }
      await init({ module_or_path: src });
    })();
    ready.catch(() => { ready = undefined; });
  }
  return ready;
}

/** Positional arguments of the raw bindings from an options object (0: the library's default limit). */
export function rawOptions(opts = {}) {
  for (const name of ['maxN', 'maxMemoryMiB']) {
    const v = opts[name];
    if (v !== undefined && (!Number.isInteger(v) || v < 1 || v > 0xffffffff)) {
      throw new RangeError(`${name} must be a positive integer, not ${v}`);
    }
  }
  const maxN = opts.maxN ?? 0;
  const maxMiB = opts.maxMemoryMiB ?? 0;
  const level = opts.level ?? 0;
  if (!Number.isInteger(level) || level < 0) throw new RangeError(`level must be a non-negative integer, not ${level}`);
  return { maxN, maxMiB, strict: !!opts.strict, normalMap: opts.normalMap ?? true, level };
}

/** The library's default limits, once loaded: [max grid side, MiB]. */
export function limits() {
  const [maxN, maxMiB] = defaultLimits();
  return { maxN, maxMemoryMiB: maxMiB };
}

function bytesOf(data) {
  if (data instanceof Uint8Array) return data;
  if (data instanceof ArrayBuffer) return new Uint8Array(data);
  if (ArrayBuffer.isView(data)) return new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  throw new TypeError('expected a Uint8Array, an ArrayBuffer or a typed array');
}

/** A raw MeshData as a plain object; each array is moved out of WebAssembly memory once and the raw object freed. */
export function meshOf(raw) {
  try {
    return {
      n: raw.n,
      level: raw.level,
      decisions: raw.decisions,
      complete: raw.complete,
      positions: raw.takePositions(),
      normals: raw.takeNormals(),
      uvs: raw.takeUvs(),
      tangents: raw.takeTangents(),
      indices: raw.takeIndices(),
      normalMap: raw.normalMapSize ? raw.takeNormalMap() : null,
      normalMapSize: raw.normalMapSize,
    };
  } finally {
    raw.free();
  }
}

/** The arrays of a mesh object, for a transfer list. */
export function transferables(mesh) {
  if (!mesh) return [];
  return [mesh.positions, mesh.normals, mesh.uvs, mesh.tangents, mesh.indices, mesh.normalMap]
    .filter(Boolean).map((a) => a.buffer);
}

function headerOf(raw) {
  if (!raw) return undefined;
  try {
    return {
      n: raw.n, bitDepth: raw.bitDepth, waveletLevels: raw.waveletLevels, mipLevels: raw.mipLevels,
      hasSideband: raw.hasSideband, normalMapSize: raw.normalMapSize,
    };
  } finally {
    raw.free();
  }
}

/** One-shot decode on this thread. */
export function decodeHere(data, opts) {
  const o = rawOptions(opts);
  return meshOf(rawDecode(bytesOf(data), o.level, o.maxN, o.maxMiB, o.strict, o.normalMap));
}

/** A push-style decoder on this thread. */
export class LocalStream {
  constructor(opts) {
    const o = rawOptions(opts);
    this.raw = new RawDecoder(o.maxN, o.maxMiB, o.strict, o.normalMap);
  }

  feed(data) { return this.raw.feed(bytesOf(data)); }

  finish() { this.raw.finish(); }

  header() { return headerOf(this.raw.header()); }

  metadata() {
    const flat = this.raw.metadata();
    const out = {};
    for (let i = 0; i + 1 < flat.length; i += 2) out[flat[i]] = flat[i + 1];
    return out;
  }

  state() { return { bytes: this.raw.bytesFed, complete: this.raw.isComplete }; }

  current(level = 0) {
    const raw = this.raw.current(level);
    return raw ? meshOf(raw) : undefined;
  }

  close() { this.raw.free(); }
}
