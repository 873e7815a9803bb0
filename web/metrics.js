// Error metrics of a decoded sequence against its original, as `meshseq eval`
// computes them (src/meshseq/metrics/metrics.h defines them):
//   KG error = 100 ||G - G'||_F / ||G - E(G)||_F, E(G) the per-frame mean of
//   each coordinate; RMSE over vertices and frames; max |coordinate error|.
// Accumulated in double, frame by frame, in the same order as the C++ code, so
// the KG error agrees with `meshseq eval` to the last printed digit (in
// practice bit for bit). Also the largest per-vertex error |p - p'| over all
// frames (the top of the heat map's colour scale).

export class ErrorAccumulator {
  constructor(vertices) {
    this.vertices = vertices;
    this.frames = 0;
    this.spreadSq = 0;
    this.errorSq = 0;
    this.maxAbs = 0;
    this.maxVertexError = 0;
    this.diagonal = 0;
  }

  // reference, test: Float32Array (or any array) of 3 V floats, one frame.
  addFrame(reference, test) {
    const v = this.vertices;
    if (v === 0) return;
    let mx = 0, my = 0, mz = 0;
    let lox = Infinity, loy = Infinity, loz = Infinity, hix = -Infinity, hiy = -Infinity, hiz = -Infinity;
    for (let i = 0; i < 3 * v; i += 3) {
      const x = reference[i], y = reference[i + 1], z = reference[i + 2];
      mx += x; my += y; mz += z;
      if (x < lox) lox = x; if (x > hix) hix = x;
      if (y < loy) loy = y; if (y > hiy) hiy = y;
      if (z < loz) loz = z; if (z > hiz) hiz = z;
    }
    mx /= v; my /= v; mz /= v;
    let spread = 0, error = 0, maxAbs = this.maxAbs, maxVertex = this.maxVertexError;
    for (let i = 0; i < 3 * v; i += 3) {
      const rx = reference[i], ry = reference[i + 1], rz = reference[i + 2];
      const dx = rx - mx, dy = ry - my, dz = rz - mz;
      const ex = rx - test[i], ey = ry - test[i + 1], ez = rz - test[i + 2];
      // Same association as the C++ loop: one coordinate at a time.
      spread += dx * dx; spread += dy * dy; spread += dz * dz;
      error += ex * ex; error += ey * ey; error += ez * ez;
      maxAbs = Math.max(maxAbs, Math.abs(ex), Math.abs(ey), Math.abs(ez));
      maxVertex = Math.max(maxVertex, Math.sqrt(ex * ex + ey * ey + ez * ez));
    }
    this.spreadSq += spread;
    this.errorSq += error;
    this.maxAbs = maxAbs;
    this.maxVertexError = maxVertex;
    if (this.frames === 0) {
      this.diagonal = Math.sqrt((hix - lox) * (hix - lox) + (hiy - loy) * (hiy - loy) + (hiz - loz) * (hiz - loz));
    }
    this.frames += 1;
  }

  result() {
    const samples = this.frames * this.vertices;
    const rmse = samples > 0 ? Math.sqrt(this.errorSq / samples) : 0;
    let kg;
    if (this.spreadSq > 0) kg = (100 * Math.sqrt(this.errorSq)) / Math.sqrt(this.spreadSq);
    else kg = this.errorSq === 0 ? 0 : Infinity;
    return {
      frames: this.frames,
      vertices: this.vertices,
      kgErrorPercent: kg,
      rmse,
      maxAbsError: this.maxAbs,
      maxVertexError: this.maxVertexError,
      psnrDb: rmse > 0 ? 20 * Math.log10(this.diagonal / rmse) : Infinity,
      bboxDiagonal: this.diagonal,
    };
  }
}

// Per-vertex error |p - p'| of one frame into out (Float32Array of V).
export function vertexErrors(reference, test, out) {
  for (let i = 0, j = 0; j < out.length; i += 3, ++j) {
    const ex = reference[i] - test[i], ey = reference[i + 1] - test[i + 1], ez = reference[i + 2] - test[i + 2];
    out[j] = Math.sqrt(ex * ex + ey * ey + ez * ez);
  }
  return out;
}
