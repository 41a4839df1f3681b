// The dashboard's decoder of binary /ws frame messages against an encoder written from the
// layout in server/ws/frame_header.hpp, plus the malformed cases it must refuse.
import { assert } from './support/harness.mjs';
import { decodeFrame } from '../../web/src/dash/frame_header.js';

function encode({ frameId, t, headYaw, view, trial, jpeg }, { magic = 'STFR', version = 1, lie = 0 } = {}) {
  const id = Buffer.from(trial, 'utf8');
  const buf = Buffer.alloc(36 + id.length + jpeg.length);
  buf.write(magic, 0, 'latin1');
  buf.writeUInt16LE(version, 4);
  buf.writeUInt16LE(36 + id.length + lie, 6);
  buf.writeBigUInt64LE(BigInt(frameId), 8);
  buf.writeDoubleLE(t, 16);
  buf.writeFloatLE(headYaw, 24);
  buf.writeInt16LE(view, 28);
  buf.writeUInt16LE(id.length, 30);
  buf.writeUInt32LE(jpeg.length, 32);
  id.copy(buf, 36);
  jpeg.copy(buf, 36 + id.length);
  return buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.length);
}

const jpeg = Buffer.from([0xff, 0xd8, 1, 2, 3, 0xff, 0xd9]);
const f = decodeFrame(encode({ frameId: 123456789012, t: 1.25, headYaw: -15.5, view: 2, trial: 'trial-é1', jpeg }));
assert(f.frameId === 123456789012, `frame id ${f.frameId}`);
assert(f.t === 1.25 && f.headYawDeg === -15.5 && f.view === 2, 'time, head yaw, view');
assert(f.trial === 'trial-é1', `trial id ${f.trial}`);
assert(Buffer.from(f.jpeg).equals(jpeg), 'JPEG bytes');
const live = decodeFrame(encode({ frameId: 1, t: 0, headYaw: 0, view: -1, trial: '', jpeg }));
assert(live.view === -1 && live.trial === '', 'live-view frame');

const refuses = (buffer, what) => {
  let threw = false;
  try { decodeFrame(buffer); } catch { threw = true; }
  assert(threw, `refuses ${what}`);
};
const good = { frameId: 1, t: 0, headYaw: 0, view: 0, trial: 'x', jpeg };
refuses(new ArrayBuffer(10), 'a short message');
refuses(encode(good, { magic: 'XXXX' }), 'a foreign magic');
refuses(encode(good, { version: 2 }), 'another version');
refuses(encode(good, { lie: 1 }), 'an inconsistent header length');
refuses(encode(good).slice(0, 40), 'a truncated JPEG');
console.log('ok - frame header');
