// Arm landmarks from video frames with MediaPipe Pose (legacy solution, loaded by record.html's
// script tag): world landmarks 11–16 with visibility per frame, stepping a <video> by seeking.
export const ARM_IDS = [11, 12, 13, 14, 15, 16];
const ASSETS = new URL('../vendor/@mediapipe/pose/', import.meta.url).href;

// MediaPipe's graph needs WebGL2; without it Pose fails later with a cryptic "loadGraph" error.
export function webgl2Problem() {
  try {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (gl) return null;
  } catch { /* reported below */ }
  return 'This browser has no WebGL2, which MediaPipe Pose needs to find the landmarks. '
    + 'Enable hardware acceleration (or use a current Chrome, Edge or Firefox) and reload.';
}

export class PoseExtractor {
  constructor() { this.pose = null; this.complexity = null; }

  async ensure(complexity) {
    if (typeof window.Pose !== 'function') throw new Error('MediaPipe Pose (pose.js) did not load');
    if (this.pose && this.complexity === complexity) return;
    if (this.pose) await this.pose.close();
    this.pose = new window.Pose({ locateFile: (file) => ASSETS + file });
    // Frames are stepped by seeking, far from real time: MediaPipe's own smoothing (which is
    // driven by wall-clock timestamps) would be wrong, so it is off; the trainer smooths later.
    this.pose.setOptions({ modelComplexity: complexity, smoothLandmarks: false, enableSegmentation: false,
      minDetectionConfidence: 0.5, minTrackingConfidence: 0.5 });
    this.pose.onResults((r) => { this.last = r; });
    this.complexity = complexity;
    await this.pose.initialize();
  }

  // One frame: 6 × [x, y, z, visibility] for ids 11..16, or null when no person was found.
  async frame(image) {
    this.last = null;
    await this.pose.send({ image });
    const world = this.last && this.last.poseWorldLandmarks;
    if (!world || world.length < 17) return null;
    return ARM_IDS.map((id) => {
      const p = world[id];
      return [p.x, p.y, p.z, p.visibility ?? 0];
    });
  }

  // Steps through the whole video at `fps` (seek, wait for `seeked`, send). onProgress(done, total).
  async extract(video, fps, complexity, onProgress = () => {}, shouldStop = () => false) {
    await this.ensure(complexity);
    this.pose.reset();  // one clip = one tracking run; never per frame
    const duration = await finiteDuration(video);
    const total = Math.max(1, Math.floor(duration * fps + 1e-6) + 1);
    const frames = [];
    for (let i = 0; i < total; ++i) {
      if (shouldStop()) throw new Error('stopped');
      await seek(video, Math.min(i / fps, Math.max(0, duration - 1e-3)));
      frames.push(await this.frame(video));
      onProgress(i + 1, total);
    }
    return { fps, frames, duration };
  }
}

export function seek(video, t) {
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => { cleanup(); reject(new Error(`seeking to ${t.toFixed(2)} s timed out`)); }, 15000);
    const done = () => { cleanup(); resolve(); };
    const fail = () => { cleanup(); reject(new Error('the video cannot be decoded')); };
    function cleanup() { clearTimeout(timer); video.removeEventListener('seeked', done); video.removeEventListener('error', fail); }
    video.addEventListener('seeked', done);
    video.addEventListener('error', fail);
    video.currentTime = t;
  });
}

// A MediaRecorder WebM reports duration Infinity until it has been seeked to the end once.
export async function finiteDuration(video) {
  if (video.readyState < 1) await new Promise((resolve, reject) => {
    video.addEventListener('loadedmetadata', resolve, { once: true });
    video.addEventListener('error', () => reject(new Error('the video cannot be decoded')), { once: true });
  });
  if (Number.isFinite(video.duration)) return video.duration;
  await seek(video, 1e7);
  const d = video.duration;
  await seek(video, 0);
  if (!Number.isFinite(d)) throw new Error('the video has no known duration');
  return d;
}
