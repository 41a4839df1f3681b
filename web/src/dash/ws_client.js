// The /ws stream: connects, subscribes to topics, decodes JSON and binary frame messages, and
// reconnects with a capped exponential backoff whenever the connection drops (server restart).
import { decodeFrame } from './frame_header.js';

export class WsClient {
  // tokenSource: () => operator token or '' — sent as the first message, never in the URL (a
  // server with public_read off streams nothing before it).
  constructor({ topics, rates = {}, onMessage, onFrame, onState, tokenSource = () => '' }) {
    this.topics = topics;
    this.tokenSource = tokenSource;
    this.rates = rates;
    this.onMessage = onMessage;
    this.onFrame = onFrame;
    this.onState = onState;
    this.delay = 250;
    this.connections = 0;
    this.stopped = false;
    this.connect();
  }

  connect() {
    const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`;
    this.onState('connecting');
    const ws = new WebSocket(url);
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    ws.onopen = () => {
      this.delay = 250;
      this.connections += 1;
      const token = this.tokenSource();
      if (token) ws.send(JSON.stringify({ type: 'auth', token }));
      ws.send(JSON.stringify({ type: 'subscribe', topics: this.topics }));
      for (const [topic, hz] of Object.entries(this.rates)) ws.send(JSON.stringify({ type: 'set_rate', topic, max_hz: hz }));
      this.onState('open', this.connections);
    };
    ws.onmessage = (m) => {
      if (typeof m.data === 'string') {
        let msg;
        try { msg = JSON.parse(m.data); } catch { return; }
        this.onMessage(msg);
      } else {
        try { this.onFrame(decodeFrame(m.data)); } catch (err) { console.warn('ws: bad frame message', err.message); }
      }
    };
    // A refused or dropped connection also fires onerror; onclose does the reconnecting.
    ws.onerror = () => {};
    ws.onclose = () => {
      if (this.ws !== ws) return;
      this.onState('closed');
      if (this.stopped) return;
      setTimeout(() => this.connect(), this.delay);
      this.delay = Math.min(this.delay * 2, 4000);
    };
  }

  close() { this.stopped = true; this.ws?.close(); }
}
