import { BufferGeometry, DataTexture, Loader, LoadingManager } from 'three';
import { DecodeOptions, GimDecoder, GimMesh } from './index.js';

export interface GimStage {
  geometry: BufferGeometry;
  /** Tangent-space normal map; null when the file has none (or normalMap is off). */
  normalMap: DataTexture | null;
  mesh: GimMesh;
  /** Open while the iteration runs (or until closed, with keepOpen); absent from parse(). */
  decoder?: GimDecoder;
  /** Bytes received so far, and the Content-Length (0 when unknown). */
  bytes: number;
  total?: number;
  complete: boolean;
}

export function toGeometry(mesh: GimMesh): BufferGeometry;
export function toNormalTexture(mesh: GimMesh): DataTexture | null;

export class GIMLoader extends Loader<GimStage> {
  constructor(manager?: LoadingManager);
  setLevel(level: number): this;
  setUseWorker(on: boolean): this;
  setNormalMap(on: boolean): this;
  setDecoderOptions(options: DecodeOptions): this;
  /** A stage each time a segment arrives. */
  stream(url: string | Response, options?: { signal?: AbortSignal; keepOpen?: boolean }): AsyncGenerator<GimStage>;
  load(url: string, onLoad?: (stage: GimStage) => void, onProgress?: (stage: GimStage) => void,
    onError?: (error: unknown) => void): void;
  parse(data: ArrayBuffer | Uint8Array): Promise<GimStage>;
}
