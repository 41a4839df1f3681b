// Polls /api/health and shows whether the server is reachable.
const badge = document.getElementById('connection');

async function poll() {
  try {
    const res = await fetch('/api/health', { cache: 'no-store' });
    const body = await res.json();
    document.getElementById('status').textContent = body.status;
    document.getElementById('version').textContent = body.version;
    badge.textContent = 'connected';
    badge.className = 'badge ok';
  } catch (err) {
    badge.textContent = 'disconnected';
    badge.className = 'badge down';
  }
}

poll();
setInterval(poll, 5000);
