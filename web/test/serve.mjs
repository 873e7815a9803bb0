// A static file server on 127.0.0.1 for the browser tests of the loader: the
// web/ folder at /, and $MESHSEQ_WEB_TEST_DIR's files at /data/. Regular
// files inside those folders only (no symlinks, no '..'); any origin may read
// them (CORS), so the same server as http://localhost:PORT is another origin.
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';

const TYPES = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json',
  '.wasm': 'application/wasm',
  '.png': 'image/png',
};

function lookup(mounts, urlPath) {
  let decoded;
  try {
    decoded = decodeURIComponent(urlPath);
  } catch {
    return null;
  }
  if (decoded.includes('\0')) return null;
  for (const [prefix, root] of mounts) {
    if (!decoded.startsWith(prefix)) continue;
    const file = path.resolve(root, `.${decoded.slice(prefix.length - 1)}`);
    if (!file.startsWith(`${path.resolve(root)}${path.sep}`)) return null;
    try {
      if (fs.lstatSync(file).isFile()) return file;
    } catch {
      return null;
    }
    return null;
  }
  return null;
}

// mounts: [['/data/', dir], ['/', webDir]], longest prefix first.
export async function serve(mounts) {
  let requests = 0;
  const server = http.createServer((req, res) => {
    requests += 1;
    const file = req.method === 'GET' ? lookup(mounts, new URL(req.url, 'http://x').pathname) : null;
    if (!file) {
      res.writeHead(404, { 'Content-Type': 'text/plain' });
      res.end('not found');
      return;
    }
    const body = fs.readFileSync(file);
    res.writeHead(200, {
      'Content-Type': TYPES[path.extname(file)] ?? 'application/octet-stream',
      'Content-Length': body.length,
      'Cache-Control': 'no-store',
      // The loader served "from a CDN": the other origin of the same server (loader.test.mjs).
      'Access-Control-Allow-Origin': '*',
    });
    res.end(body);
  });
  await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
  return {
    url: `http://127.0.0.1:${server.address().port}/`,
    get requests() {
      return requests;
    },
    close: () => new Promise((resolve) => server.close(resolve)),
  };
}
