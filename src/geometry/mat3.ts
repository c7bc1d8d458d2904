/**
 * Small 3x3 / 3-vector helpers on row-major nested arrays (doubles). These are a few lines each; the 4x4 work
 * goes through gl-matrix (mat4.ts), and keeping 3x3 maths in the same row-major form as the API boundary
 * avoids column-major conversions in the SVD and rotation code.
 */
import type { Mat3Rows } from './mat4.ts';

export function identity3(): Mat3Rows {
  return [
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
  ];
}

export function transpose3(a: Mat3Rows): Mat3Rows {
  return [0, 1, 2].map((r) => [a[0][r], a[1][r], a[2][r]]);
}

export function multiply3(a: Mat3Rows, b: Mat3Rows): Mat3Rows {
  return [0, 1, 2].map((r) => [0, 1, 2].map((c) => a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c]));
}

export function det3(a: Mat3Rows): number {
  return (
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
    a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
    a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
  );
}

export function apply3(a: Mat3Rows, v: ArrayLike<number>): number[] {
  return [0, 1, 2].map((r) => a[r][0] * v[0] + a[r][1] * v[1] + a[r][2] * v[2]);
}

export function dot3(a: ArrayLike<number>, b: ArrayLike<number>): number {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

export function cross3(a: ArrayLike<number>, b: ArrayLike<number>): number[] {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}

export function norm3(a: ArrayLike<number>): number {
  return Math.hypot(a[0], a[1], a[2]);
}

export function sub3(a: ArrayLike<number>, b: ArrayLike<number>): number[] {
  return [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
}
