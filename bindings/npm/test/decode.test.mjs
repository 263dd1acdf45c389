// The package against the native decoder: every conformance file decodes to the same render buffers (CRC-32s from
// `gimcodec decode --hash`), on the main thread and in a worker; malformed files are rejected with an exception.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { readFileSync, readdirSync, statSync, mkdtempSync } from 'node:fs';
import { gzipSync } from 'node:zlib';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

// GIMCODEC_PACKAGE: test an unpacked `npm pack` tarball instead of this folder (CI does both).
const pkg = process.env.GIMCODEC_PACKAGE ? pathToFileURL(path.join(process.env.GIMCODEC_PACKAGE, 'index.js')).href : '../index.js';
const { decode, GimDecoder, hashLine } = await import(pkg);

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../../..');
const conformance = path.join(root, 'corpus', 'conformance');
const gimcodec = process.env.GIMCODEC ?? path.join(root, 'target', 'release', 'gimcodec');
const scratch = mkdtempSync(path.join(tmpdir(), 'gimcodec-npm-'));

function native(file, level = 0) {
  try {
    const out = execFileSync(gimcodec, ['decode', file, '-o', path.join(scratch, 'x.ply'), '--hash', '--level', String(level)],
      { stdio: ['ignore', 'pipe', 'pipe'] });
    return { hash: out.toString().trim() };
  } catch (e) {
    if (e.code === 'ENOENT') throw new Error(`${gimcodec} is missing: cargo build --release first (or set GIMCODEC)`);
    return { error: e.stderr.toString().trim() };
  }
}

const files = readdirSync(conformance).filter((f) => f.endsWith('.gim')).sort();

test('the conformance set is there', () => {
  assert.ok(files.length >= 20, `only ${files.length} files in ${conformance}`);
});

for (const f of files) {
  test(`${f}: same buffers as the native decoder, or the same refusal`, async () => {
    const file = path.join(conformance, f);
    const bytes = readFileSync(file);
    const want = native(file);
    if (want.error) {
      await assert.rejects(decode(bytes), (e) => e instanceof Error && e.message.length > 0);
      return;
    }
    const got = await decode(bytes);
    assert.equal(hashLine(got), want.hash);
  });
}

test('mip levels and the analytic corpus files match too, and a worker gives the same bytes', async () => {
  for (const f of ['sphere-257.gim', 'torus-257.gim', 'tube-257.gim']) {
    const file = path.join(root, 'corpus', f);
    const bytes = readFileSync(file);
    for (const level of [0, 2]) {
      const want = native(file, level).hash;
      assert.equal(hashLine(await decode(bytes, { level })), want, `${f} level ${level}`);
    }
    const inWorker = await decode(bytes, { useWorker: true });
    assert.equal(hashLine(inWorker), native(file).hash, `${f} in a worker`);
  }
});

test('progressive decoding in a worker: stages as segments arrive, the last equal to the whole file', async () => {
  const file = path.join(root, 'corpus', 'sphere-257.gim');
  const bytes = readFileSync(file);
  const d = await GimDecoder.create({ useWorker: true });
  // A failed assertion must not leave the worker running: node would wait on it for ever.
  try {
    let stages = 0;
    for (let i = 0; i < bytes.length; i += 4096) {
      const s = await d.feed(bytes.subarray(i, i + 4096));
      if (s === 'better' || s === 'complete') {
        stages++;
        assert.ok((await d.current(0)).positions.length > 0);
      }
    }
    await d.finish();
    assert.ok(stages >= 3, `${stages} stages`);
    assert.equal(hashLine(await d.current(0)), native(file).hash);
    assert.deepEqual(await d.state(), { bytes: bytes.length, complete: true });
  } finally {
    d.close();
  }
  await assert.rejects(d.current(0), /closed/);
});

test('a truncated file and a corrupted file are rejected, not hung on', { timeout: 20000 }, async () => {
  const bytes = readFileSync(path.join(root, 'corpus', 'torus-257.gim'));
  const cut = bytes.subarray(0, bytes.length >> 1);
  await assert.rejects(decode(cut, { strict: true }), /truncated|cut/);
  await assert.rejects(decode(cut, { strict: true, useWorker: true }), /truncated|cut/);
  // Cut before its header even a lenient decoder cannot use it.
  await assert.rejects(decode(bytes.subarray(0, 10)), /header|truncated|ends/);
  const bad = Uint8Array.from(bytes);
  bad[10000] ^= 0x40; // inside the second geometry segment (GDAT at 8332)
  await assert.rejects(decode(bad), /CRC/);
  await assert.rejects(decode(bad, { useWorker: true }), /CRC/);
  const d = await GimDecoder.create();
  await assert.rejects((async () => { for (let i = 0; i < bad.length; i += 1000) await d.feed(bad.subarray(i, i + 1000)); })(), /CRC/);
  // Errors are sticky.
  await assert.rejects(d.feed(new Uint8Array(1)), /CRC/);
  await assert.rejects(decode(bytes, { maxN: 100 }), /limit/);
  await assert.rejects(decode(bytes, { level: -1 }), RangeError);
  await assert.rejects(decode('not bytes'), TypeError);
});

// 150 KB / 70 KB until files of several charts (one per part of a mesh) were decoded too: that took 9.8 KB. 160 KB /
// 72 KB until format version 3's three passes per bit plane: 6.5 KB, with the decision step kept out of line. 168 KB
// / 74 KB until format version 4's Exp-Golomb sideband lengths and the scan's per-block masks: 4.8 KB (167,184 →
// 172,006 bytes). Positions before rounding (format 4's fine values) took 3.4 KB, over the budget; a small hash set
// of the fused border triangles in place of std's HashSet and an error copy in the sticky decoder that does not box
// an I/O message won 3.6 KB back (175,395 → 171,833 bytes, 76,934 → 75,196 gzipped).
test('the decoder module stays small: at most 170 KB, 75 KB gzipped', () => {
  const wasm = path.join(process.env.GIMCODEC_PACKAGE ?? path.join(here, '..'), 'wasm', 'gimcodec_wasm_bg.wasm');
  const raw = statSync(wasm).size;
  const gz = gzipSync(readFileSync(wasm), { level: 9 }).length;
  assert.ok(raw <= 170 * 1024, `${raw} bytes`);
  assert.ok(gz <= 75 * 1024, `${gz} bytes gzipped`);
});

test('limits: the defaults are the library\'s, and a bad limit is refused before any work', async () => {
  const { limits, init } = await import(pkg);
  await init();
  assert.deepEqual(limits(), { maxN: 4097, maxMemoryMiB: 256 });
  await assert.rejects(decode(new Uint8Array(4), { maxMemoryMiB: 0 }), RangeError);
  await assert.rejects(decode(new Uint8Array(4), { maxN: 1.5, useWorker: true }), RangeError);
});
