// A decoding worker of MSQLoader's pool. It loads meshseq's decoder (msq.js
// and its WASM, from the loader's decoder path), opens the files it is sent
// and decodes the GOFs it is asked for, one message at a time, in order.
//
// In:  { type: 'init', decoder: { js, wasm } }          URLs of msq.js and msq_wasm.wasm
//      { type: 'open', task, file, name, buffer }       task 0: no reply (a file that
//                                                       another worker opened first)
//      { type: 'decode', task, file, g, into }             into: an ArrayBuffer to reuse, or undefined
//      { type: 'close', file }
// Out: { task, result } or { task, error }              error: the decoder's one line
//      open -> { header, faces }, decode -> { g, first, frames, positions, reused, ms }
let decoder = null;  // Promise of the msq.js module, its WASM loaded
const files = new Map();  // file id -> MsqFile, or the Error its open threw
let chain = Promise.resolve();

self.onmessage = ({ data }) => {
  chain = chain.then(() => handle(data));
};

async function handle(msg) {
  try {
    const { result, transfer } = await run(msg);
    if (msg.task) self.postMessage({ task: msg.task, result }, transfer);
  } catch (err) {
    if (msg.task) self.postMessage({ task: msg.task, error: err?.message ?? String(err) });
  }
}

function init({ js, wasm }) {
  decoder = import(js).then(
    async (m) => {
      await m.loadDecoder({ wasmUrl: wasm });
      return m;
    },
    (err) => {
      throw new Error(`cannot load the meshseq decoder ${js} (${err?.message ?? err}); ` +
        'MSQLoader.setDecoderPath() names the folder of msq.js');
    },
  );
  decoder.catch(() => {});  // reported with each task
}

async function run(msg) {
  switch (msg.type) {
    case 'init':
      init(msg.decoder);
      return { transfer: [] };
    case 'open': {
      const { MsqFile } = await decoder;
      let file;
      try {
        file = await MsqFile.open(msg.buffer, { name: msg.name });
      } catch (err) {
        files.set(msg.file, err);
        throw err;
      }
      files.set(msg.file, file);
      const faces = file.faces();
      return { result: { header: file.header, faces }, transfer: [faces.buffer] };
    }
    case 'decode': {
      const file = files.get(msg.file);
      if (file instanceof Error) throw file;
      if (!file) throw new Error(`file ${msg.file} is not open in this worker`);
      const start = performance.now();
      // msg.into: the buffer of a GOF the player dropped, written into when large enough.
      const gof = file.decodeGof(msg.g, { into: msg.into ? new Float32Array(msg.into) : undefined });
      const reused = msg.into !== undefined && gof.positions.buffer === msg.into;
      return { result: { ...gof, reused, ms: performance.now() - start }, transfer: [gof.positions.buffer] };
    }
    case 'close': {
      const file = files.get(msg.file);
      if (file && !(file instanceof Error)) file.close();
      files.delete(msg.file);
      return { transfer: [] };
    }
    default:
      throw new Error(`unknown message ${msg.type}`);
  }
}
