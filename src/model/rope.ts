/**
 * 2D RoPE tables for one token grid (reference §1.3), fed to the graphs as inputs so that one session
 * serves every resolution. Tokens are row-major (index = row·cols + col); head dims [0, D) rotate with the
 * row, [D, 2D) with the column (D = head_dim/2), rotate-half pairing inside each half, base 100.
 *
 * The angles are computed the way the reference fallback does, in float32 (inv_freq, then pos·inv_freq),
 * so the tables match its cos/sin to float32 rounding.
 */

export interface RopeTables {
  rows: number;
  cols: number;
  headDim: number;
  /** [N, headDim]: cos(θ) */
  cos: Float32Array;
  /** [N, headDim]: −sin(θ) in the first quarter of each half, +sin(θ) in the second (see layers.ts rope). */
  sin: Float32Array;
}

/** inv_freq[i] = 1 / base^(2i/D), i < D/2, in float32 as torch computes it. */
export function ropeInvFreq(headDim: number, base: number): Float32Array {
  const d = headDim / 2;
  const out = new Float32Array(d / 2);
  for (let i = 0; i < d / 2; i++) {
    const exponent = Math.fround(Math.fround(2 * i) / d);
    out[i] = Math.fround(1 / Math.fround(base ** exponent));
  }
  return out;
}

/** (row, col) of every token, row-major (token index = row·cols + col), flattened [N, 2]. */
export function gridPositions(rows: number, cols: number): Int32Array {
  const out = new Int32Array(rows * cols * 2);
  for (let t = 0; t < rows * cols; t++) {
    out[2 * t] = Math.floor(t / cols);
    out[2 * t + 1] = t % cols;
  }
  return out;
}

export function ropeTables(rows: number, cols: number, headDim: number, base: number): RopeTables {
  if (headDim % 4 !== 0) throw new Error(`RoPE 2D needs head_dim divisible by 4, got ${headDim}`);
  const n = rows * cols;
  const half = headDim / 2;
  const quarter = headDim / 4;
  const invFreq = ropeInvFreq(headDim, base);
  const cos = new Float32Array(n * headDim);
  const sin = new Float32Array(n * headDim);
  const positions = gridPositions(rows, cols);
  for (let t = 0; t < n; t++) {
    const pos = [positions[2 * t], positions[2 * t + 1]]; // (row, col)
    for (let j = 0; j < headDim; j++) {
      const axis = j < half ? 0 : 1;
      const i = j % half;
      const angle = Math.fround(pos[axis] * invFreq[i % quarter]);
      cos[t * headDim + j] = Math.cos(angle);
      sin[t * headDim + j] = i < quarter ? -Math.sin(angle) : Math.sin(angle);
    }
  }
  return { rows, cols, headDim, cos, sin };
}
