// The connection state in the header: connecting / connected (with reconnect count) / down.
export function connectionBadge(el) {
  return (state, connections) => {
    el.dataset.connections = String(connections ?? el.dataset.connections ?? 0);
    if (state === 'open') {
      el.textContent = connections > 1 ? `connected (reconnected ×${connections - 1})` : 'connected';
      el.className = 'badge ok';
    } else if (state === 'connecting') {
      if (!el.classList.contains('down')) { el.textContent = 'connecting…'; el.className = 'badge'; }
    } else {
      el.textContent = 'disconnected — reconnecting…';
      el.className = 'badge down';
    }
  };
}
