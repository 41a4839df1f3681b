// Decodes the binary /ws camera-frame message (server/ws/frame_header.hpp): magic "STFR",
// u16 version, u16 header_len, u64 frame_id, f64 t, f32 head_yaw_deg, i16 view,
// u16 trial_id_len, u32 jpeg_len, trial id, JPEG bytes — all little-endian.
const FIXED = 36;

export function decodeFrame(buffer) {
  if (buffer.byteLength < FIXED) throw new Error('frame message shorter than its header');
  const v = new DataView(buffer);
  const magic = String.fromCharCode(v.getUint8(0), v.getUint8(1), v.getUint8(2), v.getUint8(3));
  if (magic !== 'STFR') throw new Error('not a startle frame');
  if (v.getUint16(4, true) !== 1) throw new Error('unsupported frame header version');
  const headerLen = v.getUint16(6, true);
  const trialLen = v.getUint16(30, true);
  const jpegLen = v.getUint32(32, true);
  if (headerLen !== FIXED + trialLen || buffer.byteLength !== headerLen + jpegLen)
    throw new Error('inconsistent frame header');
  return {
    frameId: Number(v.getBigUint64(8, true)),
    t: v.getFloat64(16, true),
    headYawDeg: v.getFloat32(24, true),
    view: v.getInt16(28, true),
    trial: new TextDecoder().decode(new Uint8Array(buffer, FIXED, trialLen)),
    jpeg: new Uint8Array(buffer, headerLen, jpegLen),
  };
}
