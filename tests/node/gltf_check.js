// An independent reader and writer of the CLI's glTF files (glTF-Transform).
//   node gltf_check.js inspect FILE --vertices N [--joints K] [--animations A]
//     loads FILE, checks its mesh (and skin: JOINTS_0 / WEIGHTS_0 in range and summing to
//     1, one inverse bind matrix per joint) and prints a JSON summary; exit 1 on a mismatch.
//   node gltf_check.js animate RIGGED IN_OUT_FILE JOINT_NAME
//     adds a 1 s animation (0 -> 60 -> 0 degrees about X) of JOINT_NAME and writes it.
'use strict';
const { NodeIO } = require('@gltf-transform/core');

const io = new NodeIO();

function fail(message) {
  console.error(`gltf_check: ${message}`);
  process.exit(1);
}

function option(args, name) {
  const i = args.indexOf(`--${name}`);
  return i >= 0 ? Number(args[i + 1]) : undefined;
}

async function inspect(path, args) {
  const doc = await io.read(path);
  const root = doc.getRoot();
  const prims = root.listMeshes().flatMap((m) => m.listPrimitives());
  if (prims.length === 0) fail(`${path}: no primitives`);
  const vertices = prims.reduce((n, p) => n + p.getAttribute('POSITION').getCount(), 0);
  const skins = root.listSkins();
  const summary = { vertices, skins: skins.length, joints: 0, animations: root.listAnimations().length };
  if (skins.length > 0) {
    const skin = skins[0];
    summary.joints = skin.listJoints().length;
    if (skin.getInverseBindMatrices().getCount() !== summary.joints) fail('inverse bind matrices != joints');
    let worst = 0;
    for (const p of prims) {
      const J = p.getAttribute('JOINTS_0');
      const W = p.getAttribute('WEIGHTS_0');
      if (!J || !W) fail('a skinned primitive without JOINTS_0 / WEIGHTS_0');
      const j = [], w = [];
      for (let v = 0; v < J.getCount(); ++v) {
        J.getElement(v, j);
        W.getElement(v, w);
        if (j.some((x) => x < 0 || x >= summary.joints)) fail(`vertex ${v}: joint out of range`);
        worst = Math.max(worst, Math.abs(w.reduce((a, b) => a + b, 0) - 1));
      }
    }
    summary.max_weight_sum_error = worst;
    if (worst > 1e-4) fail(`weights do not sum to 1 (off by ${worst})`);
  }
  console.log(JSON.stringify(summary));
  const expect = { vertices: option(args, 'vertices'), joints: option(args, 'joints'),
                   animations: option(args, 'animations') };
  for (const [key, want] of Object.entries(expect)) {
    if (want !== undefined && summary[key] !== want) fail(`${path}: ${key} ${summary[key]}, expected ${want}`);
  }
}

async function animate(input, output, jointName) {
  const doc = await io.read(input);
  const root = doc.getRoot();
  const joint = root.listNodes().find((n) => n.getName() === jointName);
  if (!joint) fail(`no node named ${jointName}`);
  const buffer = root.listBuffers()[0];
  const half = (degrees) => (degrees * Math.PI) / 360;
  const q = (degrees) => [Math.sin(half(degrees)), 0, 0, Math.cos(half(degrees))];
  const times = doc.createAccessor().setType('SCALAR').setBuffer(buffer)
    .setArray(new Float32Array([0, 0.5, 1]));
  const values = doc.createAccessor().setType('VEC4').setBuffer(buffer)
    .setArray(new Float32Array([...q(0), ...q(60), ...q(0)]));
  const sampler = doc.createAnimationSampler().setInput(times).setOutput(values).setInterpolation('LINEAR');
  const channel = doc.createAnimationChannel().setTargetNode(joint).setTargetPath('rotation').setSampler(sampler);
  doc.createAnimation('wave').addSampler(sampler).addChannel(channel);
  await io.write(output, doc);
}

async function main() {
  const [command, ...args] = process.argv.slice(2);
  if (command === 'inspect') await inspect(args[0], args);
  else if (command === 'animate') await animate(args[0], args[1], args[2]);
  else fail('usage: gltf_check.js inspect FILE ... | animate IN OUT JOINT');
}

main().catch((e) => fail(e.stack || String(e)));
