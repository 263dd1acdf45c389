// gimcodec for JavaScript: decodes .gim geometry images with the library's own decoder compiled to WebAssembly, on
// the main thread or in a worker (option `useWorker`), all at once or progressively as the bytes arrive.
import { load, decodeHere, LocalStream, limits as defaultLimits, rawOptions } from './core.js';

const isNode = typeof process !== 'undefined' && !!process.versions?.node && typeof window === 'undefined';

/** Loads the WebAssembly module (optional: every call loads it on first use). */
export async function init(wasm) {
  await load(wasm);
}

/** The library's default limits (after `init`). */
export function limits() {
  return defaultLimits();
}

/** Options without what cannot cross to a worker. */
function portable(opts) {
  const { useWorker, wasm, transfer, ...rest } = opts;
  rawOptions(rest); // throws here, on the caller's thread, for bad values
  return rest;
}

/** A worker running worker.js, with request/response matching; rejects everything pending if the worker dies. */
class WorkerClient {
  static async start() {
    const url = new URL('./worker.js', import.meta.url);
    const c = new WorkerClient();
    if (isNode) {
      const { Worker } = await import('node:worker_threads');
      c.worker = new Worker(url);
      c.worker.on('message', (m) => c.settle(m));
      c.worker.on('error', (e) => c.fail(e));
      c.worker.on('exit', () => c.fail(new Error('the decoder worker exited')));
    } else {
      c.worker = new Worker(url, { type: 'module' });
      c.worker.onmessage = (e) => c.settle(e.data);
      c.worker.onerror = (e) => c.fail(new Error(e.message || 'the decoder worker failed'));
    }
    return c;
  }

  constructor() {
    this.next = 1;
    this.pending = new Map();
  }

  call(op, args, transfer = []) {
    if (this.dead) return Promise.reject(this.dead);
    const id = this.next++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      this.worker.postMessage({ id, op, args }, transfer);
    });
  }

  settle({ id, result, error }) {
    const p = this.pending.get(id);
    if (!p) return;
    this.pending.delete(id);
    if (error !== undefined) p.reject(new Error(error));
    else p.resolve(result);
  }

  fail(e) {
    this.dead ??= e;
    for (const p of this.pending.values()) p.reject(e);
    this.pending.clear();
  }

  terminate() {
    this.dead ??= new Error('the decoder was closed');
    this.worker.terminate();
  }
}

/** The input as bytes to post: a copy, unless the caller lets its buffer be transferred. */
function outgoing(data, transfer) {
  const bytes = data instanceof ArrayBuffer ? new Uint8Array(data)
    : ArrayBuffer.isView(data) ? new Uint8Array(data.buffer, data.byteOffset, data.byteLength) : null;
  if (!bytes) throw new TypeError('expected a Uint8Array, an ArrayBuffer or a typed array');
  if (transfer && bytes.byteOffset === 0 && bytes.byteLength === bytes.buffer.byteLength) {
    return [bytes, [bytes.buffer]];
  }
  return [bytes.slice(), []];
}

/**
 * Decodes a whole (or cut) .gim file to one mip level: typed arrays for positions, normals, uvs, tangents, indices
 * and the tangent-space normal map (RGBA8). Rejects with the decoder's message for a malformed file.
 */
export async function decode(data, opts = {}) {
  if (!opts.useWorker) {
    await load(opts.wasm);
    return decodeHere(data, opts);
  }
  const w = await WorkerClient.start();
  try {
    const [bytes, transfer] = outgoing(data, opts.transfer);
    return await w.call('decode', { data: bytes, opts: portable(opts), wasm: opts.wasm }, transfer);
  } finally {
    w.terminate();
  }
}

let streams = 0;

/**
 * A progressive decoder: `feed` bytes as they arrive; `current(level)` gives the best mesh so far. Every method is
 * asynchronous, so the same code runs with `useWorker` (decoding off the main thread) or without.
 */
export class GimDecoder {
  static async create(opts = {}) {
    const d = new GimDecoder();
    d.opts = opts;
    if (opts.useWorker) {
      d.worker = await WorkerClient.start();
      d.id = ++streams;
      await d.worker.call('open', { stream: d.id, opts: portable(opts), wasm: opts.wasm });
    } else {
      await load(opts.wasm);
      d.local = new LocalStream(opts);
    }
    return d;
  }

  #call(op, args = {}, transfer = []) {
    if (this.closed) return Promise.reject(new Error('the decoder was closed'));
    if (this.local) {
      try {
        return Promise.resolve(args.data ? this.local[op](args.data) : this.local[op](args.level));
      } catch (e) {
        return Promise.reject(e);
      }
    }
    return this.worker.call(op, { stream: this.id, ...args }, transfer);
  }

  /** Takes the next bytes; resolves to 'complete', 'better', 'header' or 'more'. */
  feed(data) {
    if (this.local) return this.#call('feed', { data });
    const [bytes, transfer] = outgoing(data, this.opts.transfer);
    return this.#call('feed', { data: bytes }, transfer);
  }

  /** No more bytes will come: a cut file decodes as far as it goes (unless strict). */
  finish() { return this.#call('finish'); }

  /** The header ({ n, bitDepth, waveletLevels, mipLevels, hasSideband, normalMapSize }), once it arrived. */
  header() { return this.#call('header'); }

  /** The file's metadata as an object of strings. */
  metadata() { return this.#call('metadata'); }

  /** { bytes, complete }: bytes fed so far, and whether END has been read. */
  state() { return this.#call('state'); }

  /** The best mesh of mip level `level` the bytes so far give, or undefined before the header. */
  current(level = 0) { return this.#call('current', { level }); }

  /** Frees the decoder (and ends its worker). */
  close() {
    if (this.closed) return;
    this.closed = true;
    if (this.local) this.local.close();
    else this.worker.terminate();
  }
}

let crcTable;

/**
 * CRC-32 (the zlib/PNG one) of a typed array's bytes, as `gimcodec decode --hash` prints it for each render buffer:
 * a web build can be checked against the native decoder bit for bit.
 */
export function crc32(array) {
  if (!crcTable) {
    crcTable = new Uint32Array(256);
    for (let i = 0; i < 256; i++) {
      let c = i;
      for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
      crcTable[i] = c >>> 0;
    }
  }
  const bytes = new Uint8Array(array.buffer, array.byteOffset, array.byteLength);
  let c = 0xffffffff;
  for (let i = 0; i < bytes.length; i++) c = crcTable[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return ((c ^ 0xffffffff) >>> 0).toString(16).padStart(8, '0');
}

/** The CRC-32s of a decoded mesh's arrays in the order and format `gimcodec decode --hash` prints them. */
export function hashLine(mesh) {
  const h = (a) => (a && a.length ? crc32(a) : 'none');
  return `positions ${h(mesh.positions)} normals ${h(mesh.normals)} uvs ${h(mesh.uvs)} tangents ${h(mesh.tangents)} `
    + `indices ${h(mesh.indices)} normalMap ${h(mesh.normalMap)}`;
}
