// NAO's arms in 3-D (three.js): the chain ShoulderPitch(Y) → ShoulderRoll(Z) → ElbowYaw(X) →
// ElbowRoll(Z) → WristYaw(X) with the link lengths of the robot model, posed from executed joint
// samples as they arrive, or replaying the planned trajectory on demand.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const MM = 0.01;  // scene units per millimetre

function link(length, radius, color) {
  const mesh = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, length, 16),
    new THREE.MeshStandardMaterial({ color, roughness: 0.6 }));
  mesh.rotation.z = -Math.PI / 2;  // the cylinder's axis (y) onto the link's +x
  mesh.position.x = length / 2;
  return mesh;
}

function joint(radius) {
  return new THREE.Mesh(new THREE.SphereGeometry(radius, 16, 12), new THREE.MeshStandardMaterial({ color: '#44506a' }));
}

export class Arms3D {
  constructor(container, status) {
    this.container = container;
    this.status = status;
    this.joints = {};
    this.trajectory = null;
    try {
      this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    } catch (err) {
      status.textContent = `3-D view unavailable (no WebGL: ${err.message})`;
      return;
    }
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    container.append(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color('#eef0f4');
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.1, 100);
    this.camera.position.set(4.6, 2.8, 3.4);
    this.scene.add(new THREE.HemisphereLight('#ffffff', '#8890a0', 2.2));
    const sun = new THREE.DirectionalLight('#ffffff', 1.5);
    sun.position.set(3, 6, 4);
    this.scene.add(sun);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 1.45, 0);
    this.controls.update();
    this.controls.addEventListener('change', () => this.render());
    this.robot = new THREE.Group();
    this.robot.rotation.x = -Math.PI / 2;  // NAO frame (x forward, y left, z up) → three.js (y up)
    this.scene.add(this.robot);
    this.scene.add(new THREE.GridHelper(6, 12, '#b8bec9', '#d5d9e0'));
    this.resize();
    new ResizeObserver(() => this.resize()).observe(container);
  }

  // lengths: the robot model's lengths_mm.
  build(lengths) {
    if (!this.scene) return;
    this.robot.clear();
    const L = lengths;
    const torso = new THREE.Mesh(new THREE.BoxGeometry(80 * MM, 150 * MM, 200 * MM),
      new THREE.MeshStandardMaterial({ color: '#f2f3f5', roughness: 0.5 }));
    torso.position.set(-10 * MM, 0, 20 * MM);
    const head = new THREE.Mesh(new THREE.SphereGeometry(65 * MM, 24, 16),
      new THREE.MeshStandardMaterial({ color: '#f2f3f5', roughness: 0.5 }));
    head.position.set(0, 0, (L.neck_offset_z + 55) * MM);
    const eyes = new THREE.Mesh(new THREE.BoxGeometry(10 * MM, 70 * MM, 14 * MM), new THREE.MeshStandardMaterial({ color: '#3b6fd8' }));
    eyes.position.set(60 * MM, 0, (L.neck_offset_z + 60) * MM);
    this.robot.add(torso, head, eyes);
    this.robot.position.y = 1.0;
    for (const [side, s] of [['L', 1], ['R', -1]]) {
      const color = side === 'L' ? '#3b6fd8' : '#e0803a';
      const pitch = new THREE.Group();
      pitch.position.set(0, s * L.shoulder_offset_y * MM, L.shoulder_offset_z * MM);
      const roll = new THREE.Group();
      pitch.add(roll);
      roll.add(joint(22 * MM), link(L.upper_arm_length * MM, 18 * MM, color));
      const elbowYaw = new THREE.Group();
      elbowYaw.position.set(L.upper_arm_length * MM, s * L.elbow_offset_y * MM, 0);
      roll.add(elbowYaw);
      const elbowRoll = new THREE.Group();
      elbowYaw.add(elbowRoll);
      elbowRoll.add(joint(18 * MM), link(L.lower_arm_length * MM, 15 * MM, color));
      const wrist = new THREE.Group();
      wrist.position.set(L.lower_arm_length * MM, 0, 0);
      elbowRoll.add(wrist);
      const hand = link(L.hand_offset_x * MM, 13 * MM, '#44506a');
      wrist.add(joint(14 * MM), hand);
      this.robot.add(pitch);
      this.joints[`${side}ShoulderPitch`] = (a) => { pitch.rotation.y = a; };
      this.joints[`${side}ShoulderRoll`] = (a) => { roll.rotation.z = a; };
      this.joints[`${side}ElbowYaw`] = (a) => { elbowYaw.rotation.x = a; };
      this.joints[`${side}ElbowRoll`] = (a) => { elbowRoll.rotation.z = a; };
      this.joints[`${side}WristYaw`] = (a) => { wrist.rotation.x = a; };
      // Rest pose: arms down along the body.
      this.joints[`${side}ShoulderPitch`](Math.PI / 2);
      this.joints[`${side}ShoulderRoll`](s * 0.1);
    }
    this.render();
  }

  // angles: {JointName: rad}
  pose(angles) {
    for (const [name, a] of Object.entries(angles)) if (this.joints[name] && Number.isFinite(a)) this.joints[name](a);
    this.render();
  }

  setTrajectory(joints) {
    this.trajectory = joints;
    this.status.textContent = `replay: ${joints.times_s.length} keys over ${joints.times_s.at(-1).toFixed(2)} s`;
  }

  // Plays the planned trajectory once, interpolating linearly between keys.
  replay() {
    const tr = this.trajectory;
    if (!tr || !this.scene) return;
    const start = performance.now();
    const end = tr.times_s.at(-1);
    const step = () => {
      const t = Math.min((performance.now() - start) / 1000, end);
      let k = tr.times_s.findIndex((x) => x > t);
      if (k < 0) k = tr.times_s.length - 1;
      const k0 = Math.max(0, k - 1);
      const span = tr.times_s[k] - tr.times_s[k0];
      const f = span > 0 ? (t - tr.times_s[k0]) / span : 1;
      const angles = {};
      tr.joint_names.forEach((n, i) => { angles[n] = tr.angles[k0][i] + f * (tr.angles[k][i] - tr.angles[k0][i]); });
      this.pose(angles);
      if (t < end) requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  }

  resize() {
    if (!this.renderer) return;
    const w = this.container.clientWidth || 300;
    const h = Math.max(220, Math.min(340, Math.round(w * 0.62)));
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() { if (this.renderer) this.renderer.render(this.scene, this.camera); }
}
