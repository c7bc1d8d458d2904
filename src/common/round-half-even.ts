/**
 * Round to the nearest integer, ties to even: Python 3 `round(x)`, numpy `np.round`, OpenCV `cvRound`. The
 * reference rounds this way wherever it rounds, so `Math.round` (ties up) would move sizes and crops by a pixel.
 */
export function roundHalfEven(x: number): number {
  const f = Math.floor(x);
  const d = x - f;
  if (d > 0.5) return f + 1;
  if (d < 0.5) return f;
  return f % 2 === 0 ? f : f + 1;
}
