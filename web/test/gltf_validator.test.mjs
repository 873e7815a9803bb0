// The Khronos glTF validator (npm gltf-validator, pinned in package.json) on
// meshseq's glTF basis files: every --gltf-compression mode, .glb and .gltf,
// with and without --normals, one range and several. Each must have 0 errors
// and 0 warnings. The validator does not implement EXT_meshopt_compression:
// on those files it says so (info UNSUPPORTED_EXTENSION) and, not reading
// the compressed views, takes buffer 0 (their streams) for unused (info
// UNUSED_OBJECT); no other info or hint is allowed. So each meshopt .glb is
// also validated decompressed (three.js's MeshoptDecoder, the views put back
// uncompressed and the extension removed): there the validator checks the
// decoded data, accessor bounds and KHR_mesh_quantization's formats, with
// no issue of any kind allowed.
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';

import * as validator from 'gltf-validator';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

const dir = path.join(process.env.MESHSEQ_WEB_TEST_DIR, 'gltf-validator');
const bin = process.env.MESHSEQ_BINARY;

const allowedInfos = new Set(['UNSUPPORTED_EXTENSION:EXT_meshopt_compression', 'UNUSED_OBJECT:/buffers/0']);

function encode(name, extra) {
  const out = path.join(dir, name);
  execFileSync(bin, ['encode', '-i', path.join(dir, 'demo', 'sample.glb'), '-o', out, '-y', ...extra]);
  return out;
}

fs.mkdirSync(dir, { recursive: true });
execFileSync(bin, ['demo', '-o', path.join(dir, 'demo')]);

const cases = [];
for (const mode of ['meshopt', 'quantize', 'none']) {
  for (const ext of ['glb', 'gltf']) {
    cases.push([`${mode}.${ext}`, ['--gltf-compression', mode, '--kg', '0.5']]);
    cases.push([`${mode}-normals-ranges.${ext}`, ['--gltf-compression', mode, '--kg', '0.5', '--normals',
      '--gltf-range-frames', '30']]);
  }
}

// The .glb with every EXT_meshopt_compression view decoded into a plain
// buffer 0 and the extension gone.
async function decompressed(bytes) {
  await MeshoptDecoder.ready;
  const b = Buffer.from(bytes);
  const jsonLength = b.readUInt32LE(12);
  const gltf = JSON.parse(b.subarray(20, 20 + jsonLength).toString('utf8'));
  const bin = b.subarray(28 + jsonLength);
  const parts = [];
  let at = 0;
  for (const v of gltf.bufferViews) {
    const e = v.extensions?.EXT_meshopt_compression;
    let data = bin.subarray(v.byteOffset ?? 0, (v.byteOffset ?? 0) + v.byteLength);
    if (e) {
      const out = new Uint8Array(e.count * e.byteStride);
      MeshoptDecoder.decodeGltfBuffer(out, e.count, e.byteStride, bin.subarray(e.byteOffset ?? 0, (e.byteOffset ?? 0) + e.byteLength),
        e.mode, e.filter ?? 'NONE');
      data = Buffer.from(out);
      delete v.extensions;
    }
    v.buffer = 0;
    v.byteOffset = at;
    const padded = Buffer.concat([data, Buffer.alloc((4 - (data.length % 4)) % 4)]);
    parts.push(padded);
    at += padded.length;
  }
  const newBin = Buffer.concat(parts);
  gltf.buffers = [{ byteLength: newBin.length }];
  gltf.extensionsUsed = gltf.extensionsUsed.filter((x) => x !== 'EXT_meshopt_compression');
  gltf.extensionsRequired = gltf.extensionsRequired.filter((x) => x !== 'EXT_meshopt_compression');
  let text = Buffer.from(JSON.stringify(gltf));
  text = Buffer.concat([text, Buffer.alloc((4 - (text.length % 4)) % 4, 0x20)]);
  const header = Buffer.alloc(20);
  header.writeUInt32LE(0x46546c67, 0);
  header.writeUInt32LE(2, 4);
  header.writeUInt32LE(20 + text.length + 8 + newBin.length, 8);
  header.writeUInt32LE(text.length, 12);
  header.writeUInt32LE(0x4e4f534a, 16);
  const binHeader = Buffer.alloc(8);
  binHeader.writeUInt32LE(newBin.length, 0);
  binHeader.writeUInt32LE(0x004e4942, 4);
  return new Uint8Array(Buffer.concat([header, text, binHeader, newBin]));
}

for (const [name, extra] of cases) {
  test(`gltf-validator: ${name}`, async () => {
    const file = encode(name, extra);
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: name, maxIssues: 100,
    });
    const issues = report.issues;
    const lines = issues.messages.map((m) => `${m.severity} ${m.code} ${m.pointer ?? ''} ${m.message}`);
    console.log(`${name}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ${issues.numInfos} infos, ` +
      `${issues.numHints} hints; extensions used: ${(report.info.extensionsUsed ?? []).join(', ') || 'none'}`);
    for (const l of lines) console.log(`  ${l}`);
    assert.equal(issues.numErrors, 0, lines.join('\n'));
    assert.equal(issues.numWarnings, 0, lines.join('\n'));
    assert.equal(issues.numHints, 0, lines.join('\n'));
    for (const m of issues.messages) {
      const key = m.code === 'UNSUPPORTED_EXTENSION' ? `${m.code}:EXT_meshopt_compression` : `${m.code}:${m.pointer}`;
      assert.ok(allowedInfos.has(key) && name.startsWith('meshopt'), `unexpected: ${m.code} ${m.pointer} ${m.message}`);
    }
    const used = report.info.extensionsUsed ?? [];
    const expected = name.startsWith('meshopt') ? ['EXT_meshopt_compression', 'KHR_mesh_quantization']
      : name.startsWith('quantize') ? ['KHR_mesh_quantization'] : [];
    assert.deepEqual([...used].sort(), expected);
    assert.ok(report.info.animationCount === 1, 'one animation');
    if (name.startsWith('meshopt') && name.endsWith('.glb')) {
      const plain = await validator.validateBytes(await decompressed(fs.readFileSync(file)), { uri: name, maxIssues: 100 });
      const p = plain.issues;
      const all = p.messages.map((m) => `${m.severity} ${m.code} ${m.pointer ?? ''} ${m.message}`);
      console.log(`${name} decompressed: ${p.numErrors} errors, ${p.numWarnings} warnings, ${p.numInfos} infos, ` +
        `${p.numHints} hints`);
      assert.equal(p.numErrors + p.numWarnings + p.numInfos + p.numHints, 0, all.join('\n'));
    }
  });
}
