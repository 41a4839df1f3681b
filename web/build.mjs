// Builds web/dist: our pages from src/ plus the ES-module builds of the npm libraries we use,
// copied from node_modules into dist/vendor so nothing is fetched from a CDN at run time.
// (No bundler: every browser startle supports loads ES modules and import maps natively.)
import { cpSync, existsSync, mkdirSync, rmSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const dist = join(here, 'dist');
const vendor = [
  // [package-relative source, destination under dist/vendor]
  ['three/build/three.module.js', 'three/three.module.js'],
  ['three/build/three.core.js', 'three/three.core.js'],
  ['three/examples/jsm/controls/OrbitControls.js', 'three/addons/controls/OrbitControls.js'],
  ['chart.js/dist/chart.js', 'chart.js/chart.js'],
  ['chart.js/dist/chunks', 'chart.js/chunks'],
  ['@kurkle/color/dist/color.esm.js', '@kurkle/color/color.esm.js'],
  // MediaPipe Pose (legacy solution) for the Record page: pose.js is a classic script, and it
  // fetches its wasm, graph and models (lite/full/heavy) from this folder via locateFile.
  ['@mediapipe/pose', '@mediapipe/pose'],
];

rmSync(dist, { recursive: true, force: true });
mkdirSync(dist, { recursive: true });
cpSync(join(here, 'src'), dist, { recursive: true });
for (const [from, to] of vendor) {
  const src = join(here, 'node_modules', from);
  if (!existsSync(src)) throw new Error(`build: ${src} is missing — run the setup (npm ci in web/)`);
  mkdirSync(dirname(join(dist, 'vendor', to)), { recursive: true });
  cpSync(src, join(dist, 'vendor', to), { recursive: true });
}
console.log(`build: wrote ${dist}`);
