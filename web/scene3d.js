// The 3D scene view: the static cell from /scene (floor, walls, table, tray, KR500s, bins), the robot
// from its URDF posed by each /state (base at the true pose, arm joints), the parts, case B's
// obstacles, the camera frustum, the planned base path and the arm's planned tool path, the laser
// points. three.js with its OrbitControls and urdf-loader, from web/node_modules via /vendor.
import * as THREE from 'three';
import {OrbitControls} from 'three/examples/jsm/controls/OrbitControls.js';
import URDFLoader from 'urdf-loader';
import {getJson} from './api.js';

const BACKGROUND = 0xdfe6ee;
const LASER_HEIGHT_M = 0.117;  // the scan plane of both SICK S300 (their frames in the URDF)
const FRUSTUM_DEPTH_M = 0.6;   // how far the drawn camera frustum reaches

function srgb(rgb) {
  return new THREE.Color().setRGB(rgb[0], rgb[1], rgb[2], THREE.SRGBColorSpace);
}

// A pose {p:[x,y,z], q:[w,x,y,z]} onto an Object3D.
function setPose(object, pose) {
  object.position.set(pose.p[0], pose.p[1], pose.p[2]);
  object.quaternion.set(pose.q[1], pose.q[2], pose.q[3], pose.q[0]);
}

// One shape of /scene (box, cylinder along z, or mesh) as a mesh in its body's frame.
function shapeMesh(shape, materialOptions = {}) {
  let geometry;
  if (shape.kind === 'box') {
    geometry = new THREE.BoxGeometry(...shape.size_m);
  } else if (shape.kind === 'cylinder') {
    geometry = new THREE.CylinderGeometry(shape.radius_m, shape.radius_m, shape.length_m, 32);
    geometry.rotateX(Math.PI / 2);  // three's cylinders stand along y, ours along z
  } else {
    geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(shape.vertices.flat(), 3));
    geometry.setIndex(shape.triangles.flat());
    geometry.computeVertexNormals();
  }
  const material = new THREE.MeshLambertMaterial({color: srgb(shape.color), ...materialOptions});
  const mesh = new THREE.Mesh(geometry, material);
  setPose(mesh, shape.X_BS);
  return mesh;
}

function bodyGroup(shapes, materialOptions) {
  const group = new THREE.Group();
  for (const shape of shapes) group.add(shapeMesh(shape, materialOptions));
  return group;
}

function disposeTree(object) {
  object.traverse((o) => {
    if (o.geometry) o.geometry.dispose();
    if (o.material) o.material.dispose();
  });
}

// Points that change every state (a polyline, laser points) in one buffer, grown when it must:
// a new buffer per state would leave the old ones on the GPU.
class DynamicPoints {
  constructor(object, parent) {
    this.object = object;
    this.geometry = object.geometry;
    this.grow(256);
    object.frustumCulled = false;
    parent.add(object);
  }

  grow(points) {
    this.geometry.dispose();  // frees the old buffer; the next render uploads the new one
    this.geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * points), 3));
    this.capacity = points;
  }

  // [x, y, z] points, or [x, y, ...] ones at height z.
  set(points, z = null) {
    if (points.length > this.capacity) this.grow(2 * points.length);
    const array = this.geometry.getAttribute('position').array;
    points.forEach((p, i) => array.set([p[0], p[1], z === null ? p[2] : z], 3 * i));
    this.geometry.getAttribute('position').needsUpdate = true;
    this.geometry.setDrawRange(0, points.length);
    this.count = points.length;
  }
}

const polyline = (color, parent) =>
  new DynamicPoints(new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({color})), parent);

export class Scene3D {
  constructor(container) {
    this.container = container;
    this.runId = null;
    this.state = null;
    this.frozen = false;
    this.follow = false;
    this.loadToken = 0;

    this.renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
    this.renderer.setPixelRatio(1);  // the same pixels in every browser (tests read them)
    this.container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(BACKGROUND);
    this.camera = new THREE.PerspectiveCamera(45, 4 / 3, 0.05, 100);
    this.camera.up.set(0, 0, 1);  // z up, as in W
    this.camera.position.set(-3.5, -7.5, 6.0);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 0, 0.5);
    this.controls.addEventListener('change', () => this.requestRender());
    this.controls.update();

    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x666666, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(3, -4, 8);
    this.scene.add(sun);

    this.staticGroup = new THREE.Group();
    this.scene.add(this.staticGroup);
    this.dynamicGroup = new THREE.Group();
    this.scene.add(this.dynamicGroup);
    this.parts = new Map();      // part id -> Group
    this.obstacles = new Map();  // obstacle name -> Mesh
    this.partShapes = {};
    this.basePath = polyline(0x1a9b4b, this.dynamicGroup);
    this.laser = new DynamicPoints(new THREE.Points(new THREE.BufferGeometry(),
        new THREE.PointsMaterial({color: 0xe03131, size: 3, sizeAttenuation: false})), this.dynamicGroup);
    this.estimate = new THREE.LineSegments(
        new THREE.EdgesGeometry(new THREE.BoxGeometry(1.08, 0.63, 0.7)),
        new THREE.LineBasicMaterial({color: 0x2a6fdb}));
    this.dynamicGroup.add(this.estimate);

    this.robot = null;       // the URDF robot (its root is base_link, on the floor)
    this.armPath = null;     // a polyline in base_link (the plan is in B)
    this.robotInfo = null;

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(this.container);
    this.resize();
    this.renderPending = false;
    this.renders = 0;
  }

  resize() {
    const width = Math.max(200, this.container.clientWidth);
    const height = Math.round(width * 0.75);
    this.renderer.setSize(width, height, true);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  // Renders at the next animation frame, once however many changes came before it.
  requestRender() {
    if (this.renderPending) return;
    this.renderPending = true;
    requestAnimationFrame(() => {
      this.renderPending = false;
      this.render();
    });
  }

  render() {
    this.renderer.render(this.scene, this.camera);
    ++this.renders;
  }

  async setRun(runId) {
    this.runId = runId;
    this.state = null;
    const token = ++this.loadToken;
    this.clearStatic();
    if (!runId) return this.requestRender();
    const scene = await getJson(`/api/runs/${runId}/scene`);
    if (token !== this.loadToken) return;  // another run was chosen meanwhile
    for (const body of scene.bodies) {
      // The enclosing walls would hide the cell from most viewpoints: drawn see-through.
      const options = body.name === 'walls' ? {transparent: true, opacity: 0.18, depthWrite: false} : {};
      const group = bodyGroup(body.shapes, options);
      group.name = body.name;
      setPose(group, body.X_WB);
      this.staticGroup.add(group);
    }
    this.partShapes = Object.fromEntries(Object.entries(scene.part_classes).map(([c, v]) => [c, v.shapes]));
    this.robotInfo = scene.robot;
    if (!this.robot) await this.loadRobot(scene.robot);
    if (token !== this.loadToken) return;
    // The whole cell from above its long side.
    const [x0, y0] = scene.workspace.min;
    const [x1, y1] = scene.workspace.max;
    const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
    this.controls.target.set(cx, cy - 0.5, 0.0);
    this.camera.position.set(cx, y0 - 0.7 * (y1 - y0), 1.15 * (y1 - y0));
    this.controls.update();
    if (this.state) this.apply(this.state);
    this.requestRender();
  }

  clearStatic() {
    for (const group of [...this.staticGroup.children]) {
      this.staticGroup.remove(group);
      disposeTree(group);
    }
    for (const map of [this.parts, this.obstacles]) {
      for (const object of map.values()) {
        this.dynamicGroup.remove(object);
        disposeTree(object);
      }
      map.clear();
    }
  }

  async loadRobot(info) {
    const response = await fetch(info.urdf_url, {cache: 'no-cache'});
    if (!response.ok) throw new Error(`the robot's URDF ${info.urdf_url}: HTTP ${response.status}`);
    const loader = new URDFLoader();
    const robot = loader.parse(await response.text(), info.urdf_url.replace(/[^/]*$/, ''));
    robot.traverse((o) => { if (o.isMesh) o.material.side = THREE.DoubleSide; });
    this.robot = robot;
    this.scene.add(robot);
    this.armPath = polyline(0xff7a00, robot);
    // The camera's frustum on its optical frame (x right, y down, z forward), to FRUSTUM_DEPTH_M.
    const k = info.camera;
    const corner = (u, v) => new THREE.Vector3((u - k.cx) / k.fx * FRUSTUM_DEPTH_M,
                                               (v - k.cy) / k.fy * FRUSTUM_DEPTH_M, FRUSTUM_DEPTH_M);
    const c = [corner(0, 0), corner(k.width, 0), corner(k.width, k.height), corner(0, k.height)];
    const o = new THREE.Vector3();
    const segments = [o, c[0], o, c[1], o, c[2], o, c[3], c[0], c[1], c[1], c[2], c[2], c[3], c[3], c[0]];
    const frustum = new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(segments),
                                           new THREE.LineBasicMaterial({color: 0xf2c200}));
    const lens = robot.links[k.frame] || robot.frames[k.frame];
    if (lens) lens.add(frustum);
  }

  setFollow(follow) {
    this.follow = follow;
    if (follow && this.state) this.followRobot(this.state.base_truth);
    this.requestRender();
  }

  // Keeps the view's offset from the robot: target and camera move with the base.
  followRobot(base) {
    const delta = new THREE.Vector3(base.x - this.controls.target.x, base.y - this.controls.target.y, 0);
    this.controls.target.add(delta);
    this.camera.position.add(delta);
    this.controls.update();
  }

  update(state) {
    this.state = state;
    if (!this.frozen) this.apply(state);
  }

  apply(s) {
    if (this.robot) {
      this.robot.position.set(s.base_truth.x, s.base_truth.y, 0);
      this.robot.rotation.set(0, 0, s.base_truth.yaw);
      for (const [name, value] of Object.entries(s.arm_joints || {})) this.robot.setJointValue(name, value);
      this.armPath.set(s.arm_path_B || []);
    }
    this.estimate.position.set(s.base_estimate.x, s.base_estimate.y, 0.35);
    this.estimate.rotation.set(0, 0, s.base_estimate.yaw);
    this.basePath.set(s.global_path || [], 0.02);

    this.laser.set(s.laser_points || [], LASER_HEIGHT_M);

    const seen = new Set();
    for (const part of s.parts || []) {
      seen.add(part.id);
      let group = this.parts.get(part.id);
      if (!group && this.partShapes[part.class]) {
        group = bodyGroup(this.partShapes[part.class]);
        group.name = part.id;
        this.parts.set(part.id, group);
        this.dynamicGroup.add(group);
      }
      if (group) setPose(group, part);
    }
    this.prune(this.parts, seen);

    seen.clear();
    for (const o of s.obstacles || []) {
      seen.add(o.name);
      let mesh = this.obstacles.get(o.name);
      if (!mesh) {
        const height = o.size_z_m || 1.8;
        const geometry = o.shape === 'cylinder'
          ? new THREE.CylinderGeometry(o.size_x_m / 2, o.size_x_m / 2, height, 32).rotateX(Math.PI / 2)
          : new THREE.BoxGeometry(o.size_x_m, o.size_y_m, height);
        mesh = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({color: 0x9c36b5, transparent: true, opacity: 0.75}));
        mesh.userData.height = height;
        this.obstacles.set(o.name, mesh);
        this.dynamicGroup.add(mesh);
      }
      mesh.position.set(o.pose.x, o.pose.y, mesh.userData.height / 2);
      mesh.rotation.set(0, 0, o.pose.yaw);
    }
    this.prune(this.obstacles, seen);

    if (this.follow) this.followRobot(s.base_truth);
    this.requestRender();
  }

  prune(map, seen) {
    for (const [key, object] of map) {
      if (seen.has(key)) continue;
      this.dynamicGroup.remove(object);
      disposeTree(object);
      map.delete(key);
    }
  }
}

// For tests and debugging in the browser console: the camera, what is drawn, and a way to hold the
// view still (freeze) and hide the robot so a test can tell the robot's pixels from the rest.
export function debugHandle(view) {
  return {
    get ready() { return Boolean(view.robot && view.staticGroup.children.length); },
    get state() { return view.state; },
    get renders() { return view.renders; },
    background: BACKGROUND,
    canvas: () => view.renderer.domElement,
    camera: () => ({
      position: view.camera.position.toArray(), target: view.controls.target.toArray(),
      up: view.camera.up.toArray(), fov_deg: view.camera.fov, aspect: view.camera.aspect,
      near: view.camera.near, far: view.camera.far,
      width: view.renderer.domElement.width, height: view.renderer.domElement.height,
    }),
    // The robot as drawn now: its base pose and the box (in base_link) its visuals fill.
    robot: () => {
      if (!view.robot) return null;
      view.robot.updateMatrixWorld(true);
      const inverse = view.robot.matrixWorld.clone().invert();
      const box = new THREE.Box3();
      view.robot.traverse((o) => {
        if (!o.isMesh) return;
        o.geometry.computeBoundingBox();
        box.union(o.geometry.boundingBox.clone().applyMatrix4(new THREE.Matrix4().multiplyMatrices(inverse, o.matrixWorld)));
      });
      return {base: {x: view.robot.position.x, y: view.robot.position.y, yaw: view.robot.rotation.z},
              box_B: {min: box.min.toArray(), max: box.max.toArray()}};
    },
    freeze: (frozen) => {
      view.frozen = frozen;
      if (!frozen && view.state) view.apply(view.state);
    },
    // Shows or hides the robot's own meshes (not the frustum and path drawn on it) and renders.
    setRobotVisible: (visible) => {
      if (view.robot) view.robot.traverse((o) => { if (o.isMesh) o.visible = visible; });
      view.render();
    },
    render: () => view.render(),
    counts: () => ({parts: view.parts.size, obstacles: view.obstacles.size,
                    laser: view.laser.count || 0, base_path: view.basePath.count || 0,
                    arm_path: view.armPath ? view.armPath.count || 0 : 0,
                    static_bodies: view.staticGroup.children.map((g) => g.name)}),
  };
}
