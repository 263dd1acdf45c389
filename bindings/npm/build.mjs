// Builds the decoder module: cargo (wasm32-unknown-unknown, release profile) → wasm-bindgen (ES module glue) →
// wasm-opt -O3 (binaryen from npm), with WebAssembly SIMD (every current browser, Node >= 16.4: the lifting kernels
// vectorize, 8 % faster). Prints the module's size raw and gzipped. Every missing tool is named in one line.
import { execFileSync } from 'node:child_process';
import { existsSync, readFileSync, statSync, mkdirSync } from 'node:fs';
import { gzipSync } from 'node:zlib';
import { fileURLToPath } from 'node:url';
import path from 'node:path';

const here = path.dirname(fileURLToPath(import.meta.url));
const crate = path.resolve(here, '../wasm');
const out = path.join(here, 'wasm');

function fail(line) {
  console.error(`build: ${line}`);
  process.exit(1);
}

function run(cmd, args, opts = {}) {
  try {
    const out = execFileSync(cmd, args, { stdio: ['ignore', 'pipe', 'inherit'], ...opts });
    return out ? out.toString() : '';
  } catch (e) {
    if (e.code === 'ENOENT') fail(`${cmd} is not installed`);
    fail(`${cmd} ${args.join(' ')} failed (exit ${e.status})`);
  }
}

const sysroot = run('rustc', ['--print', 'sysroot']).trim();
if (!existsSync(path.join(sysroot, 'lib', 'rustlib', 'wasm32-unknown-unknown'))) {
  fail('the wasm32-unknown-unknown target is not installed: rustup target add wasm32-unknown-unknown');
}
// The CLI must be the version of the wasm-bindgen crate the lockfile pins, or the glue will not match the module.
const lock = readFileSync(path.join(crate, 'Cargo.lock'), 'utf8');
const want = /name = "wasm-bindgen"\nversion = "([^"]+)"/.exec(lock)?.[1];
if (!want) fail('bindings/wasm/Cargo.lock names no wasm-bindgen version');
let have = '';
try {
  have = execFileSync('wasm-bindgen', ['--version']).toString().trim().split(' ')[1];
} catch {
  fail(`wasm-bindgen is not installed: cargo install wasm-bindgen-cli --version ${want}`);
}
if (have !== want) fail(`wasm-bindgen ${have} does not match the crate's ${want}: cargo install wasm-bindgen-cli --version ${want}`);

// Panic messages carry source paths: map the checkout and cargo's registry to fixed names, so the module's bytes do
// not depend on where it was built.
const root = path.resolve(here, '../..');
const cargoHome = process.env.CARGO_HOME ?? path.join(process.env.HOME ?? '/', '.cargo');
const remap = `--remap-path-prefix=${root}=gimcodec --remap-path-prefix=${cargoHome}=cargo`;
const rustflags = [process.env.RUSTFLAGS, '-C target-feature=+simd128', remap].filter(Boolean).join(' ');
run('cargo', ['build', '--release', '--locked', '--target', 'wasm32-unknown-unknown'],
  { cwd: crate, stdio: ['ignore', 'inherit', 'inherit'], env: { ...process.env, RUSTFLAGS: rustflags } });
mkdirSync(out, { recursive: true });
const built = path.join(crate, 'target', 'wasm32-unknown-unknown', 'release', 'gimcodec_wasm.wasm');
run('wasm-bindgen', ['--target', 'web', '--out-dir', out, '--out-name', 'gimcodec_wasm', '--no-typescript', built]);
const wasm = path.join(out, 'gimcodec_wasm_bg.wasm');
const opt = path.join(here, 'node_modules', '.bin', 'wasm-opt');
if (!existsSync(opt)) fail('wasm-opt is missing: run npm install in bindings/npm (it comes with the binaryen package)');
run(opt, ['-O3', '--enable-bulk-memory', '--enable-nontrapping-float-to-int', '--enable-sign-ext',
  '--enable-mutable-globals', '--strip-debug', '--strip-producers', wasm, '-o', wasm]);
const raw = statSync(wasm).size;
const gz = gzipSync(readFileSync(wasm), { level: 9 }).length;
console.log(`build: wasm/gimcodec_wasm_bg.wasm ${raw} bytes, ${gz} gzipped`);
