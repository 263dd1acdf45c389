// The viewer: streams a .gim (throttled, so the stages are visible), shows each better surface as it arrives, then
// lets you pick a mip level and switch the normal map. `window.gimViewer` exposes what happened, for the browser test.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GIMLoader, toGeometry, toNormalTexture } from 'gimcodec/three';
import { hashLine } from 'gimcodec';

const $ = (id) => document.getElementById(id);
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
$('view').appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2024);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
const controls = new OrbitControls(camera, renderer.domElement);
scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.set(2, 3, 4);
scene.add(sun);
const material = new THREE.MeshStandardMaterial({ color: 0xb8c0cc, roughness: 0.55, metalness: 0.0 });
const mesh = new THREE.Mesh(new THREE.BufferGeometry(), material);
scene.add(mesh);

function resize() {
  renderer.setSize(window.innerWidth, window.innerHeight);
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();
renderer.setAnimationLoop(() => { controls.update(); renderer.render(scene, camera); });

const viewer = { stages: [], done: null, error: null, hash: null, triangles: 0 };
window.gimViewer = viewer;
let decoder = null;
let normalTexture = null;
let framed = false;

function show(geometry, texture) {
  mesh.geometry.dispose();
  mesh.geometry = geometry;
  normalTexture?.dispose();
  normalTexture = texture;
  material.normalMap = $('normals').checked ? texture : null;
  material.needsUpdate = true;
  if (!framed) {
    const s = geometry.boundingSphere;
    controls.target.copy(s.center);
    camera.position.copy(s.center).add(new THREE.Vector3(0.6, 0.4, 1).normalize().multiplyScalar(s.radius * 3));
    camera.near = s.radius / 100;
    camera.far = s.radius * 100;
    camera.updateProjectionMatrix();
    framed = true;
  }
}

function stats(extra = '') {
  const s = viewer.stages.at(-1);
  $('stats').textContent = s ? [
    `stage ${viewer.stages.length}: ${s.bytes} of ${s.total || '?'} bytes${s.complete ? ' (complete)' : ''}`,
    `grid ${s.n}×${s.n}, level ${s.level}, ${viewer.triangles} triangles`,
    `lossless PSNR ${viewer.psnr ?? 'unknown'}`,
    extra,
  ].join('\n') : extra;
}

/** A Response whose body trickles out at `rate` bytes per second (0: as fast as it comes). */
function throttled(response, rate) {
  if (!rate) return response;
  const piece = Math.max(512, rate >> 4);
  const body = response.body.pipeThrough(new TransformStream({
    async transform(chunk, ctl) {
      for (let i = 0; i < chunk.byteLength; i += piece) {
        await new Promise((r) => setTimeout(r, (1000 * piece) / rate));
        ctl.enqueue(chunk.subarray(i, i + piece));
      }
    },
  }));
  return new Response(body, { headers: response.headers });
}

async function open(response) {
  decoder?.close();
  decoder = null;
  viewer.stages = [];
  viewer.error = null;
  framed = false;
  $('error').textContent = '';
  const loader = new GIMLoader().setUseWorker($('worker').checked).setLevel(0);
  let last;
  for await (const s of loader.stream(throttled(response, Number($('throttle').value)), { keepOpen: true })) {
    decoder = s.decoder;
    last = s;
    viewer.triangles = s.mesh.indices.length / 3;
    viewer.stages.push({ bytes: s.bytes, total: s.total, complete: s.complete, n: s.mesh.n, level: 0 });
    show(s.geometry, s.normalMap);
    stats();
  }
  if (!last) throw new Error('the file ended before its first segment');
  viewer.hash = hashLine(last.mesh);
  const header = await decoder.header();
  const meta = await decoder.metadata();
  viewer.psnr = meta['remesh.psnr_db'] ? `${meta['remesh.psnr_db']} dB` : undefined;
  $('level').max = String(header.mipLevels - 1);
  $('level').value = '0';
  $('levelValue').textContent = '0';
  stats(`mip levels ${header.mipLevels}, normal map ${header.normalMapSize ? `${header.normalMapSize}²` : 'none'}`);
}

function run(promise) {
  viewer.done = promise.catch((e) => {
    viewer.error = e.message;
    $('error').textContent = e.message;
  });
  return viewer.done;
}

async function fromUrl(url) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
  await open(response);
}

$('load').onclick = () => run(fromUrl($('url').value));
$('pick').onchange = (e) => e.target.files[0] && run(open(new Response(e.target.files[0].stream())));
const drop = $('drop');
drop.ondragover = (e) => { e.preventDefault(); drop.classList.add('over'); };
drop.ondragleave = () => drop.classList.remove('over');
drop.ondrop = (e) => {
  e.preventDefault();
  drop.classList.remove('over');
  const f = e.dataTransfer.files[0];
  if (f) run(open(new Response(f.stream())));
};
$('level').oninput = async (e) => {
  const level = Number(e.target.value);
  $('levelValue').textContent = String(level);
  if (!decoder) return;
  const m = await decoder.current(level);
  viewer.triangles = m.indices.length / 3;
  viewer.stages.at(-1).n = m.n;
  viewer.stages.at(-1).level = level;
  show(toGeometry(m), toNormalTexture(m));
  stats();
};
$('normals').onchange = () => { material.normalMap = $('normals').checked ? normalTexture : null; material.needsUpdate = true; };

const params = new URLSearchParams(location.search);
if (params.has('throttle')) {
  const rate = params.get('throttle');
  if (![...$('throttle').options].some((o) => o.value === rate)) $('throttle').add(new Option(`${rate} B/s`, rate));
  $('throttle').value = rate;
}
if (params.has('worker')) $('worker').checked = params.get('worker') !== '0';
if (params.has('file')) $('url').value = params.get('file');
run(fromUrl($('url').value));
