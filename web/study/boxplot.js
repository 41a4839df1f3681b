// Grouped boxplots as plain SVG (like the paper's Fig. 11): one slot per item, one box per
// group. Boxes span the quartiles, the line is the median, whiskers reach the most extreme
// values within 1.5 IQR of the box (Tukey) and points beyond are drawn as outliers.
const NS = 'http://www.w3.org/2000/svg';
export const GROUP_COLOURS = ['#2f6db5', '#e07b39', '#3a9a5b', '#8e5cb5', '#c0392b', '#7f8c8d'];

function node(tag, attrs = {}, text) {
  const n = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) n.setAttribute(k, String(v));
  if (text !== undefined) n.textContent = text;
  return n;
}

// Type-7 quantile of sorted values (as the server computes them).
export function quantile(sorted, p) {
  if (!sorted.length) return NaN;
  const h = p * (sorted.length - 1);
  const lo = Math.floor(h);
  const hi = Math.min(lo + 1, sorted.length - 1);
  return sorted[lo] + (h - lo) * (sorted[hi] - sorted[lo]);
}

export function boxStats(values) {
  const sorted = [...values].sort((a, b) => a - b);
  if (!sorted.length) return null;
  const q1 = quantile(sorted, 0.25), median = quantile(sorted, 0.5), q3 = quantile(sorted, 0.75);
  const iqr = q3 - q1;
  const inside = sorted.filter((v) => v >= q1 - 1.5 * iqr && v <= q3 + 1.5 * iqr);
  return { q1, median, q3, low: inside[0], high: inside[inside.length - 1],
    outliers: sorted.filter((v) => v < q1 - 1.5 * iqr || v > q3 + 1.5 * iqr), n: sorted.length };
}

// items: [{id, groups: {label: [values]}}]; groups: labels in order; scale: {min, max}.
export function groupedBoxplot({ items, groups, scale, title = '' }) {
  const slot = Math.max(64, groups.length * 30 + 20);
  const margin = { top: 40, right: 20, bottom: 60, left: 48 };
  const plotH = 300;
  const width = margin.left + margin.right + slot * items.length;
  const height = margin.top + plotH + margin.bottom;
  const svg = node('svg', { xmlns: NS, viewBox: `0 0 ${width} ${height}`, width, height, 'font-family': 'sans-serif', 'font-size': 12, role: 'img' });
  svg.append(node('rect', { x: 0, y: 0, width, height, fill: '#ffffff' }));
  if (title) svg.append(node('text', { x: margin.left, y: 20, 'font-size': 14, 'font-weight': 'bold' }, title));
  const lo = scale.min - 0.5, hi = scale.max + 0.5;
  const y = (v) => margin.top + plotH * (1 - (v - lo) / (hi - lo));
  for (let v = scale.min; v <= scale.max; v++) {
    svg.append(node('line', { x1: margin.left, x2: width - margin.right, y1: y(v), y2: y(v), stroke: '#e3e7ec' }));
    svg.append(node('text', { x: margin.left - 8, y: y(v) + 4, 'text-anchor': 'end' }, String(v)));
  }
  svg.append(node('line', { x1: margin.left, x2: margin.left, y1: margin.top, y2: margin.top + plotH, stroke: '#444' }));
  const boxW = Math.min(24, (slot - 20) / groups.length - 6);
  items.forEach((item, i) => {
    const x0 = margin.left + slot * i;
    svg.append(node('text', { x: x0 + slot / 2, y: margin.top + plotH + 20, 'text-anchor': 'middle' }, item.id));
    groups.forEach((g, k) => {
      const s = boxStats(item.groups[g] || []);
      if (!s) return;
      const colour = GROUP_COLOURS[k % GROUP_COLOURS.length];
      const cx = x0 + 10 + (slot - 20) * (k + 0.5) / groups.length;
      const box = node('g', { class: 'box', 'data-item': item.id, 'data-group': g });
      box.append(node('line', { x1: cx, x2: cx, y1: y(s.low), y2: y(s.q1), stroke: '#333' }));
      box.append(node('line', { x1: cx, x2: cx, y1: y(s.q3), y2: y(s.high), stroke: '#333' }));
      for (const v of [s.low, s.high]) box.append(node('line', { x1: cx - boxW / 4, x2: cx + boxW / 4, y1: y(v), y2: y(v), stroke: '#333' }));
      box.append(node('rect', { x: cx - boxW / 2, y: y(s.q3), width: boxW, height: Math.max(1, y(s.q1) - y(s.q3)),
        fill: colour, 'fill-opacity': 0.55, stroke: colour }));
      box.append(node('line', { x1: cx - boxW / 2, x2: cx + boxW / 2, y1: y(s.median), y2: y(s.median), stroke: '#111', 'stroke-width': 2 }));
      for (const v of s.outliers) box.append(node('circle', { cx, cy: y(v), r: 3, fill: 'none', stroke: colour }));
      box.append(node('title', {}, `${item.id} · ${g}: n=${s.n}, median ${s.median}, IQR ${s.q1}–${s.q3}`));
      svg.append(box);
    });
  });
  // Legend.
  groups.forEach((g, k) => {
    const lx = margin.left + k * 150, ly = height - 18;
    svg.append(node('rect', { x: lx, y: ly - 10, width: 14, height: 14, fill: GROUP_COLOURS[k % GROUP_COLOURS.length], 'fill-opacity': 0.55 }));
    svg.append(node('text', { x: lx + 20, y: ly + 2 }, g));
  });
  return svg;
}

export function svgText(svg) {
  return '<?xml version="1.0" encoding="UTF-8"?>\n' + new XMLSerializer().serializeToString(svg);
}

// Renders the SVG into a canvas at `scale`× and resolves with a PNG blob.
export function svgToPng(svg, scale = 2) {
  return new Promise((resolve, reject) => {
    const width = Number(svg.getAttribute('width')), height = Number(svg.getAttribute('height'));
    const img = new Image();
    const url = URL.createObjectURL(new Blob([svgText(svg)], { type: 'image/svg+xml' }));
    img.onload = () => {
      const canvas = document.createElement('canvas');
      canvas.width = width * scale;
      canvas.height = height * scale;
      const ctx = canvas.getContext('2d');
      ctx.scale(scale, scale);
      ctx.drawImage(img, 0, 0, width, height);
      URL.revokeObjectURL(url);
      canvas.toBlob((b) => (b ? resolve(b) : reject(new Error('PNG encoding failed'))), 'image/png');
    };
    img.onerror = () => { URL.revokeObjectURL(url); reject(new Error('could not render the SVG')); };
    img.src = url;
  });
}
