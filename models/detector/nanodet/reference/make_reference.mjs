// Dev-time tool: runs the original TF.js NanoDet graph (tfjs CPU backend, the runtime it was
// published for) on a synthetic input that C++ can regenerate exactly, and writes sampled output
// tensors plus whole-tensor sums as the golden reference for startle's ONNX converter.
// Usage: node make_reference.mjs MODEL_JSON OUT_JSON   (after `npm ci` in this folder)
import * as tf from '@tensorflow/tfjs-core';
import '@tensorflow/tfjs-backend-cpu';
import { loadGraphModel } from '@tensorflow/tfjs-converter';
import fs from 'node:fs';
import path from 'node:path';

const [modelJson, outJson] = process.argv.slice(2);
if (!modelJson || !outJson) { console.error('usage: node make_reference.mjs MODEL_JSON OUT_JSON'); process.exit(2); }
const SIDE = 416, STEP = 53;  // sample every 53rd element (prime, so all channels get visited)

// The input formula is duplicated in tests/detector/nanodet_golden_test.cpp: integer maths then
// a power-of-two division, so both sides get bit-identical float32 values.
function input_value(c, h, w) { return ((h * w * 3 + c * 17 + h + 5 * w) % 256) / 64 - 2; }

await tf.setBackend('cpu');
const model = JSON.parse(fs.readFileSync(modelJson, 'utf8'));
const dir = path.dirname(modelJson);
const shards = model.weightsManifest.flatMap((g) => g.paths.map((p) => fs.readFileSync(path.join(dir, p))));
const weightData = new Uint8Array(Buffer.concat(shards)).buffer;
const handler = { load: async () => ({
  modelTopology: model.modelTopology, format: model.format, generatedBy: model.generatedBy,
  convertedBy: model.convertedBy, signature: model.signature,
  weightSpecs: model.weightsManifest.flatMap((g) => g.weights), weightData,
}) };
const graph = await loadGraphModel(handler);

const data = new Float32Array(3 * SIDE * SIDE);
for (let c = 0; c < 3; ++c) for (let h = 0; h < SIDE; ++h) for (let w = 0; w < SIDE; ++w) data[(c * SIDE + h) * SIDE + w] = input_value(c, h, w);
const names = Object.keys(model.signature.outputs).map((k) => k.replace(/:0$/, '')).sort();
const outs = graph.execute(tf.tensor(data, [1, 3, SIDE, SIDE]), names.map((n) => `${n}:0`));
const result = { tool: 'make_reference.mjs', runtime: `tfjs-core ${tf.version_core} cpu`, input: 'input_value(c,h,w) = ((h*w*3 + c*17 + h + 5*w) % 256)/64 - 2', step: STEP, outputs: {} };
names.forEach((n, i) => {
  const v = outs[i].dataSync();
  let sum = 0, sumsq = 0;
  for (const x of v) { sum += x; sumsq += x * x; }
  const samples = [];
  for (let k = 0; k < v.length; k += STEP) samples.push(Number(v[k].toPrecision(7)));
  result.outputs[n] = { shape: outs[i].shape, sum, sum_sq: sumsq, samples };
});
fs.writeFileSync(outJson, JSON.stringify(result) + '\n');
console.log(`wrote ${outJson}: ${names.map((n) => `${n} ${result.outputs[n].shape}`).join(', ')}`);
