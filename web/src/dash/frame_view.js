// One camera view on a canvas: the JPEG scaled to fit, detection boxes with label and
// confidence on top (boxes are in the view's own pixels), the winner's box emphasised.
const COLORS = { dog: '#e0803a', human: '#3b6fd8', window: '#2aa7b8', door: '#8a63c9', television: '#c9a227' };

export class FrameView {
  constructor(canvas, title) {
    this.canvas = canvas;
    this.title = title;
    this.clear();
  }

  clear() {
    this.image = null;
    this.boxes = null;
    this.size = null;
    this.highlight = null;
    this.canvas.dataset.boxes = '';
    this.canvas.dataset.image = '';
    this.draw();
  }

  async setJpeg(bytes) {
    const bitmap = await createImageBitmap(new Blob([bytes], { type: 'image/jpeg' }));
    this.setImage(bitmap);
  }

  async setImageUrl(url) {
    const res = await fetch(url);
    if (!res.ok) throw new Error(`image ${url}: HTTP ${res.status}`);
    this.setImage(await createImageBitmap(await res.blob()));
  }

  setImage(bitmap) {
    this.image = bitmap;
    this.canvas.dataset.image = 'loaded';
    this.draw();
  }

  // detections: {width, height, boxes: [{label, object, confidence, box: [x, y, w, h]}]}
  setDetections(d) {
    this.boxes = d.boxes || [];
    this.size = { w: d.width, h: d.height };
    this.canvas.dataset.boxes = String(this.boxes.length);
    this.draw();
  }

  setHighlight(objectName) { this.highlight = objectName; this.draw(); }

  setTitle(text) { if (this.title) this.title.textContent = text; }

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const cssW = c.clientWidth || 320;
    const srcW = this.image?.width || this.size?.w || 640;
    const srcH = this.image?.height || this.size?.h || 480;
    const cssH = Math.round((cssW * srcH) / srcW);
    c.style.height = `${cssH}px`;
    c.width = Math.round(cssW * dpr);
    c.height = Math.round(cssH * dpr);
    const g = c.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.fillStyle = '#20252f';
    g.fillRect(0, 0, cssW, cssH);
    if (this.image) g.drawImage(this.image, 0, 0, cssW, cssH);
    else {
      g.fillStyle = '#8a93a6';
      g.font = '13px system-ui, sans-serif';
      g.textAlign = 'center';
      g.fillText('no image yet', cssW / 2, cssH / 2);
      g.textAlign = 'left';
    }
    if (!this.boxes) return;
    const sx = cssW / (this.size?.w || srcW);
    const sy = cssH / (this.size?.h || srcH);
    g.font = '600 12px system-ui, sans-serif';
    for (const b of this.boxes) {
      const [x, y, w, h] = b.box;
      const color = COLORS[b.object] || '#9aa3b5';
      const strong = this.highlight && b.object === this.highlight;
      g.lineWidth = strong ? 3.5 : 2;
      g.strokeStyle = color;
      g.setLineDash(b.object ? [] : [5, 4]);
      g.strokeRect(x * sx, y * sy, w * sx, h * sy);
      g.setLineDash([]);
      const text = `${b.label}${b.object && b.object !== b.label ? ` → ${b.object}` : ''} ${(b.confidence * 100).toFixed(0)}%`;
      const tw = g.measureText(text).width + 8;
      const ty = Math.max(0, y * sy - 17);
      g.fillStyle = color;
      g.fillRect(x * sx, ty, tw, 17);
      g.fillStyle = '#fff';
      g.fillText(text, x * sx + 4, ty + 13);
    }
  }
}
