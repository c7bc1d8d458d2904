/** Minimal reader for the golden `.npy` files (little-endian f4/f8/i4/i8, C order). Test support only. */
import { readFileSync } from 'node:fs';
import { parseNpy, type NpyArray } from './npy-parse.ts';

export { parseNpy, type NpyArray };

export function readNpy(path: string): NpyArray {
  return parseNpy(new Uint8Array(readFileSync(path)));
}
