// The decoder in a Web Worker or a Node worker thread: requests { id, op, args } come in, replies { id, result } or
// { id, error } go out, with every typed array of a result transferred (not copied).
import { load, decodeHere, LocalStream, transferables } from './core.js';

const streams = new Map();

async function handle(op, args) {
  await load(args.wasm);
  switch (op) {
    case 'decode':
      return decodeHere(args.data, args.opts);
    case 'open':
      streams.set(args.stream, new LocalStream(args.opts));
      return null;
    case 'feed':
      return streams.get(args.stream).feed(args.data);
    case 'finish':
      return streams.get(args.stream).finish();
    case 'header':
      return streams.get(args.stream).header();
    case 'metadata':
      return streams.get(args.stream).metadata();
    case 'state':
      return streams.get(args.stream).state();
    case 'current':
      return streams.get(args.stream).current(args.level);
    case 'close':
      streams.get(args.stream)?.close();
      streams.delete(args.stream);
      return null;
    default:
      throw new Error(`unknown request ${op}`);
  }
}

async function respond(post, { id, op, args }) {
  try {
    const result = await handle(op, args);
    const mesh = result && result.positions ? result : null;
    post({ id, result }, transferables(mesh));
  } catch (e) {
    post({ id, error: e instanceof Error ? e.message : String(e) });
  }
}

if (typeof self !== 'undefined' && typeof self.postMessage === 'function' && typeof window === 'undefined') {
  self.onmessage = (e) => respond((m, t) => self.postMessage(m, t), e.data);
} else {
  const { parentPort } = await import('node:worker_threads');
  parentPort.on('message', (m) => respond((msg, t) => parentPort.postMessage(msg, t), m));
}
