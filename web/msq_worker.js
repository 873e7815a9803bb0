// The decoding worker of the viewer: opens a .msq and decodes it GOF by GOF,
// posting each GOF's positions as soon as it is ready, so the page stays
// responsive and can start playing before the whole file is decoded.
//
// In:  { type: 'open', buffer: ArrayBuffer, name }   (the buffer is transferred)
// Out: { type: 'header', header, faces }             faces: Uint32Array
//      { type: 'gof', g, first, frames, positions, ms }  positions: Float32Array
//      { type: 'done', decodeMs, openMs, frames }
//      { type: 'error', message }
import { MsqFile } from './msq.js';

self.onmessage = async (event) => {
  const msg = event.data;
  if (msg.type !== 'open') return;
  let file = null;
  try {
    const t0 = performance.now();
    file = await MsqFile.open(msg.buffer, { name: msg.name });
    const openMs = performance.now() - t0;
    const faces = file.faces();
    self.postMessage({ type: 'header', header: file.header, faces }, [faces.buffer]);
    let decodeMs = 0;
    for (let g = 0; g < file.header.gofCount; ++g) {
      const start = performance.now();
      const gof = file.decodeGof(g);
      const ms = performance.now() - start;
      decodeMs += ms;
      self.postMessage({ type: 'gof', ...gof, ms }, [gof.positions.buffer]);
    }
    self.postMessage({ type: 'done', decodeMs, openMs, frames: file.header.frames });
  } catch (err) {
    self.postMessage({ type: 'error', message: err.message ?? String(err) });
  } finally {
    file?.close();
  }
};
