/** Where the WebAssembly module comes from: a URL, a fetch Response, its bytes or a compiled module. */
export type WasmSource = string | URL | Response | ArrayBuffer | ArrayBufferView | WebAssembly.Module;

/** File bytes: a Uint8Array (or any typed array / DataView over them) or an ArrayBuffer. */
export type Bytes = ArrayBuffer | ArrayBufferView;

export interface DecodeOptions {
  /** Mip level to build: 0 is the full n×n grid, k the ((n−1)/2^k+1)² one. Default 0. */
  level?: number;
  /** Decode the normal map when the file has one. Default true. */
  normalMap?: boolean;
  /** Refuse cut files instead of decoding what arrived. Default false. */
  strict?: boolean;
  /** Largest grid side accepted (default 4097). */
  maxN?: number;
  /** Largest total of decode buffers in MiB, checked before anything is allocated (default 256). */
  maxMemoryMiB?: number;
  /** Decode in a Web Worker (a worker thread in Node), off the calling thread. Default false. */
  useWorker?: boolean;
  /** With useWorker: transfer the input's buffer to the worker instead of copying it (the caller loses it). */
  transfer?: boolean;
  /** Where to load the module from (default: beside this package's index.js). */
  wasm?: WasmSource;
}

/** One decoded mip level, ready for GPU buffers. One vertex per grid sample; mates along the cut coincide. */
export interface GimMesh {
  /** Samples per side of this level. */
  n: number;
  level: number;
  /** Geometry decisions decoded so far. */
  decisions: number;
  /** Every bit plane of the geometry was decoded. */
  complete: boolean;
  /** x, y, z per vertex. */
  positions: Float32Array;
  /** Smooth unit normals per vertex, shared by mates. */
  normals: Float32Array;
  /** Texture coordinates per vertex (texel centres of the normal map). */
  uvs: Float32Array;
  /** x, y, z, w per vertex for the tangent-space normal map; empty without one. */
  tangents: Float32Array;
  /** Counter-clockwise triangles. */
  indices: Uint32Array;
  /** Tangent-space normal map, RGBA8, normalMapSize² texels, row 0 at v = 0; null without one. */
  normalMap: Uint8Array | null;
  normalMapSize: number;
}

export interface GimHeader {
  n: number;
  bitDepth: number;
  waveletLevels: number;
  mipLevels: number;
  hasSideband: boolean;
  /** 0 when the file has no normal map. */
  normalMapSize: number;
}

/** 'complete': END was read; 'better': a segment was decoded; 'header': the header became readable; 'more': nothing new. */
export type FeedStatus = 'complete' | 'better' | 'header' | 'more';

/** Loads the WebAssembly module (every call loads it on first use, so this is optional). */
export function init(wasm?: WasmSource): Promise<void>;

/** The library's default limits (after init). */
export function limits(): { maxN: number; maxMemoryMiB: number };

/** Decodes a whole (or cut) file; rejects with the decoder's message for a malformed one. */
export function decode(data: Bytes, options?: DecodeOptions): Promise<GimMesh>;

/** A progressive decoder: feed bytes as they arrive, ask for the best mesh so far. */
export class GimDecoder {
  static create(options?: DecodeOptions): Promise<GimDecoder>;
  feed(data: Bytes): Promise<FeedStatus>;
  /** No more bytes will come: a cut file decodes as far as it goes (unless strict). */
  finish(): Promise<void>;
  header(): Promise<GimHeader | undefined>;
  metadata(): Promise<Record<string, string>>;
  state(): Promise<{ bytes: number; complete: boolean }>;
  /** The best mesh of a mip level so far; undefined before the header. */
  current(level?: number): Promise<GimMesh | undefined>;
  close(): void;
}

/** CRC-32 of a typed array's bytes, as hex (what `gimcodec decode --hash` prints per buffer). */
export function crc32(array: ArrayBufferView): string;

/** The line `gimcodec decode --hash` prints for the same file and level. */
export function hashLine(mesh: GimMesh): string;
