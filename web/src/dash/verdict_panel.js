// The verdict and the spoken sentence; on SimRobot the speech WAV stored with the trial plays in
// the browser (autoplay when allowed, otherwise the player's own button).
import { mediaUrl } from './rest.js';

export class VerdictPanel {
  constructor(root) {
    this.verdict = root.querySelector('.verdict');
    this.detail = root.querySelector('.verdict-detail');
    this.sentence = root.querySelector('.sentence');
    this.audio = root.querySelector('audio');
    this.clear();
  }

  clear() {
    this.verdict.textContent = '–';
    this.verdict.dataset.verdict = '';
    this.verdict.className = 'verdict';
    this.detail.textContent = '';
    this.sentence.textContent = '';
    this.audio.removeAttribute('src');
    this.audio.hidden = true;
    this.expected = '';
  }

  setExpected(expected) { this.expected = expected || ''; }

  setVerdict(v) {
    this.verdict.textContent = v.verdict;
    this.verdict.dataset.verdict = v.verdict;
    const expected = v.expected_verdict ?? this.expected;
    const match = expected ? (expected === v.verdict ? 'match' : 'mismatch') : '';
    this.verdict.className = `verdict ${match}`;
    const parts = [];
    if (v.in_view) parts.push(`best pair: ${v.instance} + the sound "${v.sound.replaceAll('_', ' ')}" (score ${v.score.toFixed(3)})`);
    else if (v.reason) parts.push(v.reason);
    if (expected) parts.push(`expected: ${expected} — ${match}`);
    this.detail.textContent = parts.join(' · ');
    this.sentence.textContent = v.sentence ? `“${v.sentence}”` : '';
  }

  // speech event: {text, wav, duration_s}; the recorder stores the WAV as media "speech.wav".
  setSpeech(trialId, s, { autoplay = true } = {}) {
    if (s.text) this.sentence.textContent = `“${s.text}”`;
    if (!s.wav) return;
    this.audio.src = mediaUrl(trialId, 'speech.wav');
    this.audio.hidden = false;
    if (autoplay) this.audio.play().catch(() => { /* autoplay refused: the controls stay */ });
  }
}
