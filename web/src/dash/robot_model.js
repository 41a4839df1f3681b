// The robot model the server runs with (joint limits and link lengths), from GET /api/robot.
export async function loadRobotModel(rest) {
  const m = await rest.get('/api/robot');
  if (!m || !m.joints || !m.lengths_mm) throw new Error('GET /api/robot: no joints/lengths in the answer');
  return m;
}
