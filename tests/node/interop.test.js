// An independent client of posetransfer.v1: @grpc/grpc-js + @grpc/proto-loader for the
// API, grpc-health-check for health, and Google's own Draco build (draco3d) to encode the
// meshes and decode the answers. POSETRANSFER_ADDRESS names the running server.
'use strict';

const assert = require('node:assert/strict');
const path = require('node:path');
const test = require('node:test');

const grpc = require('@grpc/grpc-js');
const protoLoader = require('@grpc/proto-loader');
const draco3d = require('draco3d');
const health = require('grpc-health-check');

const address = process.env.POSETRANSFER_ADDRESS;
const protoRoot = path.resolve(__dirname, '../../proto');

function loadApi() {
  const definition = protoLoader.loadSync('posetransfer/v1/posetransfer.proto', {
    includeDirs: [protoRoot],
    keepCase: true,
    longs: Number,
    enums: String,
    defaults: true,
  });
  return grpc.loadPackageDefinition(definition).posetransfer.v1;
}

// A closed, tall UV sphere: rings x segments vertices plus two poles.
function tallSphere(rings, segments, stretch) {
  const positions = [0, stretch, 0, 0, -stretch, 0];
  for (let r = 1; r < rings; r++) {
    const theta = (Math.PI * r) / rings;
    for (let s = 0; s < segments; s++) {
      const phi = (2 * Math.PI * s) / segments;
      positions.push(0.3 * Math.sin(theta) * Math.cos(phi), stretch * Math.cos(theta),
                     0.2 * Math.sin(theta) * Math.sin(phi));
    }
  }
  const at = (r, s) => 2 + (r - 1) * segments + (s % segments);
  const faces = [];
  for (let s = 0; s < segments; s++) {
    faces.push(0, at(1, s + 1), at(1, s));
    faces.push(1, at(rings - 1, s), at(rings - 1, s + 1));
    for (let r = 1; r + 1 < rings; r++) {
      faces.push(at(r, s), at(r, s + 1), at(r + 1, s));
      faces.push(at(r, s + 1), at(r + 1, s + 1), at(r + 1, s));
    }
  }
  return { positions: new Float32Array(positions), faces: new Uint32Array(faces) };
}

// Draco bytes of `mesh` with draco3d's default (edgebreaker) encoder, which reorders
// vertices: the server must answer in the order draco3d decodes them.
function encode(encoderModule, mesh) {
  const builder = new encoderModule.MeshBuilder();
  const dracoMesh = new encoderModule.Mesh();
  const numPoints = mesh.positions.length / 3;
  builder.AddFacesToMesh(dracoMesh, mesh.faces.length / 3, mesh.faces);
  builder.AddFloatAttributeToMesh(dracoMesh, encoderModule.POSITION, numPoints, 3, mesh.positions);
  const encoder = new encoderModule.Encoder();
  encoder.SetAttributeQuantization(encoderModule.POSITION, 16);
  const out = new encoderModule.DracoInt8Array();
  const length = encoder.EncodeMeshToDracoBuffer(dracoMesh, out);
  assert.ok(length > 0, 'draco3d failed to encode');
  const bytes = Buffer.alloc(length);
  for (let i = 0; i < length; i++) bytes[i] = out.GetValue(i) & 0xff;
  [out, encoder, dracoMesh, builder].forEach((o) => encoderModule.destroy(o));
  return bytes;
}

function decode(decoderModule, bytes) {
  const decoder = new decoderModule.Decoder();
  const buffer = new decoderModule.DecoderBuffer();
  buffer.Init(new Int8Array(bytes.buffer, bytes.byteOffset, bytes.length), bytes.length);
  const mesh = new decoderModule.Mesh();
  const status = decoder.DecodeBufferToMesh(buffer, mesh);
  assert.ok(status.ok(), `draco3d cannot decode: ${status.error_msg()}`);
  const faces = [];
  const face = new decoderModule.DracoInt32Array();
  for (let f = 0; f < mesh.num_faces(); f++) {
    decoder.GetFaceFromMesh(mesh, f, face);
    faces.push(face.GetValue(0), face.GetValue(1), face.GetValue(2));
  }
  const attribute = decoder.GetAttribute(mesh, decoder.GetAttributeId(mesh, decoderModule.POSITION));
  const values = new decoderModule.DracoFloat32Array();
  decoder.GetAttributeFloatForAllPoints(mesh, attribute, values);
  const positions = [];
  for (let i = 0; i < values.size(); i++) positions.push(values.GetValue(i));
  const result = { numPoints: mesh.num_points(), faces, positions };
  [values, face, mesh, buffer, decoder].forEach((o) => decoderModule.destroy(o));
  return result;
}

function unary(client, method, request) {
  return new Promise((resolve, reject) => {
    client[method](request, { deadline: Date.now() + 60000 }, (error, response) =>
      error ? reject(error) : resolve(response));
  });
}

async function waitUntilServing() {
  const Health = grpc.makeGenericClientConstructor(health.service, 'Health');
  const client = new Health(address, grpc.credentials.createInsecure());
  for (let attempt = 0; attempt < 600; attempt++) {
    try {
      const r = await unary(client, 'check', { service: '' });
      if (r.status === 'SERVING' || r.status === 1) return client;
    } catch (e) {
      // not up yet
    }
    await new Promise((done) => setTimeout(done, 100));
  }
  throw new Error(`server at ${address} never became SERVING`);
}

test('Transfer through grpc-js with draco3d meshes keeps the decoded vertex order', async () => {
  assert.ok(address, 'set POSETRANSFER_ADDRESS');
  const encoderModule = await draco3d.createEncoderModule({});
  const decoderModule = await draco3d.createDecoderModule({});
  const healthClient = await waitUntilServing();
  healthClient.close();

  const api = loadApi();
  const client = new api.PoseTransfer(address, grpc.credentials.createInsecure(), {
    'grpc.max_receive_message_length': 64 << 20,
  });
  const sourceBytes = encode(encoderModule, tallSphere(24, 32, 2.0));
  const targetBytes = encode(encoderModule, tallSphere(16, 20, 2.5));
  const source = decode(decoderModule, sourceBytes);  // what this client holds

  const models = await unary(client, 'ListModels', {});
  assert.ok(models.models.some((m) => m.name === 'humanoid'), 'the humanoid model is listed');
  const response = await unary(client, 'Transfer', {
    model: { name: 'humanoid' },
    source: { draco: sourceBytes },
    target: { draco: targetBytes },
    options: { output: { weights_format: 'WEIGHTS_FORMAT_DENSE' } },
  });
  const result = decode(decoderModule, response.deformed_draco);
  assert.equal(result.numPoints, source.numPoints);
  assert.deepEqual(result.faces, source.faces, 'faces refer to the source as draco3d decoded it');
  assert.ok(result.positions.every(Number.isFinite), 'finite positions');
  const k = response.weights.joint_names.length;
  assert.ok(k > 0);
  assert.equal(response.weights.dense.length, source.numPoints * k);
  for (let i = 0; i < source.numPoints; i++) {
    let sum = 0;
    for (let j = 0; j < k; j++) sum += response.weights.dense[i * k + j];
    assert.ok(Math.abs(sum - 1) < 1e-4, `weights of vertex ${i} sum to ${sum}`);
  }
  assert.equal(response.source_keypoints.positions.length, 3 * k);
  assert.equal(response.model.name, 'humanoid');
  assert.ok(response.model.version >= 1);

  // A broken upload is INVALID_ARGUMENT with google.rpc.BadRequest details.
  await assert.rejects(
    unary(client, 'Transfer', {
      model: { name: 'humanoid' },
      source: { draco: Buffer.from('junk') },
      target: { draco: targetBytes },
    }),
    (error) => {
      assert.equal(error.code, grpc.status.INVALID_ARGUMENT);
      assert.match(error.details, /source\.draco/);
      assert.ok(error.metadata.get('grpc-status-details-bin').length > 0);
      return true;
    });
  client.close();
});
