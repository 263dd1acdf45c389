// WASM decode speed in Node against the native library: the file criterion's `pipeline` group decodes (the analytic
// sphere at 257², 1 bit per sample, geometry only), decoded to level 0's render buffers as the one-shot `decode` does.
// Native figure: cargo bench --bench codec -- sphere257.decode_render_buffers (same work, same file).
// Run: npm run bench (after npm run build and cargo build --release).
import { execFileSync } from 'node:child_process';
import { readFileSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { decode, init } from './index.js';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const gimcodec = process.env.GIMCODEC ?? path.join(root, 'target', 'release', 'gimcodec');
const dir = mkdtempSync(path.join(tmpdir(), 'gimcodec-bench-'));
const lossless = path.join(dir, 'sphere.gim');
const coded = path.join(dir, 'sphere-1bps.gim');
execFileSync(gimcodec, ['generate', 'sphere', '--size', '257', '-o', lossless], { stdio: 'ignore' });
execFileSync(gimcodec, ['encode', lossless, '-o', coded, '--bpp', '1', '--normal-share', '0'], { stdio: 'ignore' });
const bytes = readFileSync(coded);
await init();

const runs = Number(process.env.RUNS ?? 200);
for (let i = 0; i < 20; i++) await decode(bytes, { normalMap: false });
const times = [];
for (let i = 0; i < runs; i++) {
  const t = process.hrtime.bigint();
  const m = await decode(bytes, { normalMap: false });
  times.push(Number(process.hrtime.bigint() - t) / 1e6);
  if (m.indices.length !== 6 * 256 * 256) throw new Error('unexpected mesh');
}
times.sort((a, b) => a - b);
const median = times[runs >> 1];
console.log(`wasm decode → render buffers, sphere 257² at 1 b/s (${bytes.length} bytes): median ${median.toFixed(2)} ms, fastest ${times[0].toFixed(2)} ms over ${runs} runs`);
