// The deployment manifests parse and agree with the image and the server: ports, paths,
// the user, probe service names, drain time, and names that refer to each other.
//   ROOT=<repository> NODE_PATH=<node_modules> node --test deploy_manifests.test.js
'use strict';
const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');
const test = require('node:test');
const YAML = require('yaml');

const root = process.env.ROOT || path.resolve(__dirname, '../..');
const read = (p) => fs.readFileSync(path.join(root, p), 'utf8');

// The runtime stage of the Dockerfile: EXPOSE, VOLUME, USER, HEALTHCHECK, CMD, the uid.
function runtimeImage() {
  const text = read('Dockerfile').replace(/\\\n/g, ' ');
  const stages = text.split(/^FROM /m);
  const runtime = stages[stages.length - 1];
  const line = (keyword) => (runtime.match(new RegExp(`^${keyword} (.*)$`, 'm')) || [])[1];
  return {
    exposed: line('EXPOSE').trim().split(/\s+/).map(Number),
    volume: line('VOLUME').trim(),
    user: line('USER').trim(),
    uid: Number(runtime.match(/useradd [^\n]*--uid (\d+)/)[1]),
    healthcheck: line('HEALTHCHECK'),
    entrypoint: JSON.parse(line('ENTRYPOINT')),
    cmd: JSON.parse(line('CMD')),
  };
}

// --flag=value from an argument list.
function flag(args, name) {
  const prefix = `--${name}=`;
  const arg = args.find((a) => a.startsWith(prefix));
  return arg === undefined ? undefined : arg.slice(prefix.length);
}
const portOf = (address) => Number(address.split(':').pop());

// Health service names the server registers (server/pose_transfer_server.cc).
function healthServices() {
  const source = read('server/pose_transfer_server.cc');
  return [...source.matchAll(/SetServingStatus\("([^"]*)"/g)].map((m) => m[1]);
}

function k8s(file) {
  return YAML.parseAllDocuments(read(`deploy/k8s/${file}`)).map((d) => {
    assert.deepEqual(d.errors, [], `${file} parses`);
    return d.toJS();
  });
}

const image = runtimeImage();
const grpcPort = portOf(flag(image.cmd, 'address'));
const metricsPort = portOf(flag(image.cmd, 'metrics_address'));
const drainSeconds = Number(flag(image.cmd, 'drain_seconds'));

test('the image exposes the ports its command listens on and health-checks itself', () => {
  assert.deepEqual(image.exposed.sort(), [grpcPort, metricsPort].sort());
  assert.equal(flag(image.cmd, 'model_root'), image.volume);
  assert.deepEqual(image.entrypoint, ['posetransfer-server']);
  assert.match(image.healthcheck, /"posetransfer", "health"/);
  assert.equal(image.user, 'posetransfer:posetransfer');
  assert.ok(image.uid > 0);
});

test('compose serves the image command on its ports and shares the volume with the trainer', () => {
  const compose = YAML.parse(read('deploy/compose.yaml'));
  const server = compose.services.server;
  assert.deepEqual(server.command, image.cmd);
  const published = server.ports.map((p) => Number(p.split(':').pop()));
  assert.deepEqual(published.sort(), image.exposed.sort());
  assert.ok(server.volumes.includes(`models:${image.volume}`));
  const trainer = compose.services.trainer;
  assert.ok(trainer.volumes.includes(`models:${image.volume}`));
  assert.match(trainer.command.join(' '), new RegExp(`--model_root ${image.volume}( |$)`));
  assert.ok(Number.parseInt(server.stop_grace_period, 10) > drainSeconds);
  assert.deepEqual(server.healthcheck.test.slice(1, 3), ['posetransfer', 'health']);
  assert.ok('models' in compose.volumes);
});

test('the Deployment agrees with the image: ports, probes, paths, user, drain', () => {
  const [deployment] = k8s('deployment.yaml');
  assert.equal(deployment.kind, 'Deployment');
  const pod = deployment.spec.template.spec;
  const server = pod.containers.find((c) => c.name === 'server');
  const ports = Object.fromEntries(server.ports.map((p) => [p.name, p.containerPort]));
  assert.equal(ports.grpc, portOf(flag(server.args, 'address')));
  assert.equal(ports.metrics, portOf(flag(server.args, 'metrics_address')));
  assert.deepEqual(Object.values(ports).sort(), image.exposed.sort());
  assert.equal(flag(server.args, 'model_root'), image.volume);
  const services = healthServices();
  for (const probe of ['readinessProbe', 'livenessProbe', 'startupProbe']) {
    assert.equal(server[probe].grpc.port, ports.grpc, `${probe} port`);
    assert.ok(services.includes(server[probe].grpc.service || ''), `${probe} service is served`);
  }
  assert.equal(server.readinessProbe.grpc.service, 'posetransfer.v1.PoseTransfer');
  const mount = server.volumeMounts.find((m) => m.mountPath === image.volume);
  assert.ok(mount && mount.readOnly, 'models mounted read-only at the image volume');
  assert.equal(pod.securityContext.runAsUser, image.uid);
  assert.ok(pod.terminationGracePeriodSeconds > Number(flag(server.args, 'drain_seconds')) + 5);
  assert.ok(server.resources.requests.cpu && server.resources.limits.memory);
  const claim = pod.volumes.find((v) => v.name === mount.name).persistentVolumeClaim.claimName;
  const [pvc] = k8s('pvc.yaml');
  assert.equal(pvc.metadata.name, claim);
  assert.ok(pvc.spec.accessModes.includes('ReadWriteMany'));
  // The seeding init container copies from the image's models into the claim.
  const seed = pod.initContainers[0];
  assert.match(seed.command.join(' '), new RegExp(`${image.volume}/\\. `));
});

test('Service, HPA and PDB select and name the Deployment', () => {
  const [deployment] = k8s('deployment.yaml');
  const labels = deployment.spec.template.metadata.labels;
  const selects = (selector) => Object.entries(selector).every(([k, v]) => labels[k] === v);
  const [service] = k8s('service.yaml');
  assert.equal(service.spec.clusterIP, 'None', 'headless');
  assert.ok(selects(service.spec.selector));
  const named = Object.fromEntries(
    deployment.spec.template.spec.containers[0].ports.map((p) => [p.name, p.containerPort]));
  for (const p of service.spec.ports) assert.ok(p.targetPort in named, `targetPort ${p.targetPort}`);
  const [hpa] = k8s('hpa.yaml');
  assert.equal(hpa.spec.scaleTargetRef.name, deployment.metadata.name);
  assert.equal(hpa.spec.scaleTargetRef.kind, 'Deployment');
  assert.ok(hpa.spec.minReplicas >= 2 && hpa.spec.maxReplicas > hpa.spec.minReplicas);
  const [pdb] = k8s('pdb.yaml');
  assert.ok(selects(pdb.spec.selector.matchLabels));
  const kustomization = YAML.parse(read('deploy/k8s/kustomization.yaml'));
  for (const file of kustomization.resources) assert.ok(fs.existsSync(path.join(root, 'deploy/k8s', file)));
});

test('the trainer Job publishes into the same claim at the model root', () => {
  const [job] = k8s('trainer-job.yaml');
  const pod = job.spec.template.spec;
  const train = pod.containers[0];
  const script = train.args.join(' ');
  const root = script.match(/--model_root (\S+)/)[1];
  const mount = train.volumeMounts.find((m) => m.mountPath === root);
  assert.ok(mount && !mount.readOnly);
  const [pvc] = k8s('pvc.yaml');
  assert.equal(pod.volumes.find((v) => v.name === mount.name).persistentVolumeClaim.claimName,
               pvc.metadata.name);
  const work = script.match(/--work_dir (\S+)/)[1];
  assert.ok(train.volumeMounts.some((m) => work.startsWith(m.mountPath)), 'work dir is writable');
  assert.equal(pod.securityContext.runAsUser, image.uid);
  assert.match(script, /posetransfer-train /);
});
