// Where a demonstration's video comes from: a file (a Blob URL) or the webcam, recorded with
// MediaRecorder first (extraction is far slower than real time without a GPU), optionally with
// a startle sound a random 1–3 s after "go" so the reaction is real.
export function showFile(video, file) {
  if (video.dataset.url) URL.revokeObjectURL(video.dataset.url);
  video.srcObject = null;
  const url = URL.createObjectURL(file);
  video.dataset.url = url;
  video.src = url;
  video.load();
}

export class WebcamRecorder {
  constructor(video) { this.video = video; this.stream = null; this.recorder = null; this.chunks = []; }

  async start() {
    if (!navigator.mediaDevices?.getUserMedia)
      throw new Error('no camera access here (needs http://127.0.0.1, localhost or https)');
    this.stream = await navigator.mediaDevices.getUserMedia({ video: { width: 640, height: 480 }, audio: false });
    this.video.srcObject = this.stream;
    await this.video.play();
  }

  go(withSound) {
    this.chunks = [];
    const type = ['video/webm;codecs=vp9', 'video/webm', 'video/mp4'].find((t) => MediaRecorder.isTypeSupported(t));
    this.recorder = new MediaRecorder(this.stream, type ? { mimeType: type } : {});
    this.recorder.ondataavailable = (e) => { if (e.data.size) this.chunks.push(e.data); };
    this.recorder.start(250);
    if (withSound) this.soundTimer = setTimeout(playStartleSound, 1000 + Math.random() * 2000);
  }

  // Resolves with the recording as a Blob and releases the camera.
  stop() {
    clearTimeout(this.soundTimer);
    return new Promise((resolve) => {
      this.recorder.onstop = () => {
        for (const t of this.stream.getTracks()) t.stop();
        this.video.srcObject = null;
        resolve(new Blob(this.chunks, { type: this.recorder.mimeType || 'video/webm' }));
      };
      this.recorder.stop();
    });
  }
}

// A short, loud broadband burst with a fast attack: the kind of sound that startles.
export function playStartleSound() {
  const ctx = new AudioContext();
  const n = Math.floor(ctx.sampleRate * 0.6);
  const buffer = ctx.createBuffer(1, n, ctx.sampleRate);
  const data = buffer.getChannelData(0);
  for (let i = 0; i < n; ++i) data[i] = (Math.random() * 2 - 1) * Math.exp(-i / (ctx.sampleRate * 0.12));
  const src = ctx.createBufferSource();
  src.buffer = buffer;
  src.connect(ctx.destination);
  src.onended = () => ctx.close();
  src.start();
}
