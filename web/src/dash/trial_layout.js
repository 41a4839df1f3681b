// The markup of a trial view (shared by the live dashboard and the stored-trial page).
export function trialLayout({ live = false } = {}) {
  const views = [0, 1, 2].map((i) => `
        <figure class="view-cell"><figcaption class="view-title" data-view="${i}">view ${i}</figcaption>
          <canvas class="view" data-view="${i}"></canvas></figure>`).join('') + (live ? `
        <figure class="view-cell live-cell"><figcaption id="live-title">live view</figcaption>
          <canvas id="live-view" class="view"></canvas></figure>` : '');
  return `
    <h2 class="trial-header">no trial yet</h2>
    <section class="panel views-panel"><h3>Captured views (detections)${live ? ' and the live camera' : ''}</h3><div class="views${live ? ' with-live' : ''}">${views}</div></section>
    <section class="panel pie-panel"><h3>Eq. 2 pair scores</h3>
      <div class="pie-box"><canvas class="pie"></canvas></div><p class="pie-caption"></p></section>
    <section class="panel verdict-panel"><h3>Verdict</h3>
      <p class="verdict">–</p><p class="verdict-detail"></p><p class="sentence"></p>
      <audio controls preload="none" hidden></audio></section>
    <section class="panel sound-panel"><h3>Sound</h3>
      <div class="meter"><div class="meter-fill"></div><div class="meter-peak" hidden></div></div><p class="meter-text"></p>
      <canvas class="timeline"></canvas>
      <div class="sound-grid"><div><canvas class="polar"></canvas><p class="polar-text small"></p></div>
        <div class="class-bars"></div></div></section>
    <section class="panel trajectory-panel"><h3>Arm joints over time since the onset (°)</h3>
      <p class="small"><span class="key planned">planned</span> <span class="key executed">executed</span> <span class="key limits">joint limits</span> · <span class="trajectory-status"></span></p><div class="trajectories"></div></section>
    <section class="panel arms-panel"><h3>3-D arms <button type="button" class="replay-arms">replay</button></h3>
      <div class="arms3d"></div><p class="arms-status small"></p></section>
    <section class="panel timing-panel"><h3>Stage timings (paper Table 2)</h3>
      <table class="timings"><thead><tr><th>stage</th><th class="num">this trial (s)</th><th class="num">paper (s)</th></tr></thead>
      <tbody></tbody></table></section>`;
}
