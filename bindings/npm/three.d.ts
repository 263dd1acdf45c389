import { BufferGeometry, DataTexture, LoadingManager } from 'three';
import { Bytes, DecodeOptions, GimDecoder, GimMesh } from './index.js';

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

/**
 * A three.js loader (at run time a subclass of three's Loader, so a LoadingManager, setPath and setRequestHeader work
 * as usual); typed on its own because its progress callback gets stages, not ProgressEvents.
 */
export class GIMLoader {
  constructor(manager?: LoadingManager);
  manager: LoadingManager;
  path: string;
  setPath(path: string): this;
  setRequestHeader(header: Record<string, string>): this;
  setLevel(level: number): this;
  setUseWorker(on: boolean): this;
  setNormalMap(on: boolean): this;
  setDecoderOptions(options: DecodeOptions): this;
  /** A stage each time a segment arrives. */
  stream(url: string | Response, options?: { signal?: AbortSignal; keepOpen?: boolean }): AsyncGenerator<GimStage>;
  load(url: string, onLoad?: (stage: GimStage) => void, onProgress?: (stage: GimStage) => void,
    onError?: (error: unknown) => void): void;
  parse(data: Bytes): Promise<GimStage>;
}
