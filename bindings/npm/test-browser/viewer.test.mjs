// The viewer page in a real browser (Debian's chromium, driven by playwright-core; nothing is downloaded): it loads a
// corpus .gim through the three.js loader as the bytes trickle in, shows at least three progressive stages, ends with
// the native decoder's exact buffers, draws the surface, and logs no errors. Run: npm run test:browser.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { createServer } from 'node:http';
import { execFileSync } from 'node:child_process';
import { readFile, writeFile } from 'node:fs/promises';
import { existsSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../../..');
const gimcodec = process.env.GIMCODEC ?? path.join(root, 'target', 'release', 'gimcodec');
const browserPath = process.env.CHROMIUM ?? '/usr/bin/chromium';
const scratch = mkdtempSync(path.join(tmpdir(), 'gimcodec-browser-'));
const types = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.wasm': 'application/wasm', '.gim': 'application/octet-stream', '.json': 'application/json' };

/** A static server of the repository (what `python3 -m http.server` at the root does), on a free port. */
async function serve() {
  const server = createServer(async (req, res) => {
    const url = new URL(req.url, 'http://x');
    const file = path.join(root, decodeURIComponent(url.pathname));
    if (!file.startsWith(root)) return res.writeHead(403).end();
    try {
      const body = await readFile(file);
      res.writeHead(200, { 'Content-Type': types[path.extname(file)] ?? 'application/octet-stream', 'Content-Length': body.length });
      res.end(body);
    } catch {
      res.writeHead(404).end();
    }
  });
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  return server;
}

function nativeHash(file) {
  if (!existsSync(gimcodec)) throw new Error(`${gimcodec} is missing: cargo build --release first (or set GIMCODEC)`);
  return execFileSync(gimcodec, ['decode', file, '-o', path.join(scratch, 'x.ply'), '--hash'], { stdio: ['ignore', 'pipe', 'ignore'] })
    .toString().trim();
}

test('the viewer streams a corpus file progressively and ends with the native decoder\'s buffers', { timeout: 180000 }, async () => {
  if (!existsSync(browserPath)) throw new Error(`no browser at ${browserPath}: apt-get install chromium (or set CHROMIUM)`);
  const want = nativeHash(path.join(root, 'corpus', 'sphere-257.gim'));
  const server = await serve();
  const browser = await chromium.launch({
    executablePath: browserPath,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
  });
  try {
    for (const worker of [false, true]) {
      const page = await browser.newPage({ viewport: { width: 800, height: 600 } });
      const problems = [];
      page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
      page.on('pageerror', (e) => problems.push(`page: ${e.message}`));
      page.on('requestfailed', (r) => problems.push(`request: ${r.url()}`));
      page.on('response', (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`); });
      const { port } = server.address();
      // 110 KB at 64 KB/s: about two seconds of segments arriving.
      await page.goto(`http://127.0.0.1:${port}/web/index.html?file=../corpus/sphere-257.gim&throttle=65536&worker=${worker ? 1 : 0}`);
      await page.waitForFunction(() => window.gimViewer && (window.gimViewer.hash || window.gimViewer.error), null, { timeout: 120000 });
      const v = await page.evaluate(() => ({ ...window.gimViewer, done: undefined }));
      assert.equal(v.error, null, `viewer error: ${v.error}`);
      assert.ok(v.stages.length >= 3, `${v.stages.length} stages`);
      assert.ok(v.stages.every((s, i) => i === 0 || s.bytes > v.stages[i - 1].bytes), 'stages in byte order');
      assert.equal(v.hash, want, 'final buffers equal the native decoder\'s');
      // Let a frame render, then count the pixels that are not background.
      await page.waitForTimeout(500);
      const drawn = await page.evaluate(() => {
        const src = document.querySelector('#view canvas');
        const c = document.createElement('canvas');
        c.width = src.width;
        c.height = src.height;
        const g = c.getContext('2d');
        g.drawImage(src, 0, 0);
        const d = g.getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4) {
          if (Math.abs(d[i] - 0x1d) + Math.abs(d[i + 1] - 0x20) + Math.abs(d[i + 2] - 0x24) > 40) n++;
        }
        return n / (c.width * c.height);
      });
      const shot = await page.screenshot({ type: 'png' });
      await writeFile(path.join(scratch, `viewer${worker ? '-worker' : ''}.png`), shot);
      assert.ok(shot.length > 10000, `screenshot of ${shot.length} bytes`);
      assert.ok(drawn > 0.05, `only ${(100 * drawn).toFixed(2)} % of the canvas shows the surface`);
      // The mip-level slider builds level 2 (65×65) from the same decoder.
      await page.evaluate(() => { const s = document.getElementById('level'); s.value = '2'; s.dispatchEvent(new Event('input')); });
      await page.waitForFunction(() => window.gimViewer.stages.at(-1).n === 65, null, { timeout: 20000 });
      assert.deepEqual(problems, []);
      console.log(`viewer${worker ? ' (worker)' : ''}: ${v.stages.length} stages, ${(100 * drawn).toFixed(1)} % surface pixels, screenshot ${path.join(scratch, `viewer${worker ? '-worker' : ''}.png`)}`);
      await page.close();
    }
  } finally {
    await browser.close();
    server.close();
  }
});
