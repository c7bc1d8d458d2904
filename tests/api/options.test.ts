/** The API's shared argument checks and result assembly (src/api/options.ts), used by both front doors. */
import { describe, expect, it } from 'vitest';
import { checkLive, checkLoadOptions, relativePoseResult } from '../../src/api/options.ts';
import { Reloc3rError } from '../../src/api/errors.ts';
import type { Mat4Rows } from '../../src/geometry/mat4.ts';
import { yawPose } from '../support/synthetic-poses.ts';

function invalid(run: () => unknown): Reloc3rError {
  try {
    run();
  } catch (e) {
    if (e instanceof Reloc3rError) return e;
    throw e;
  }
  throw new Error('expected a Reloc3rError');
}

/** [R t; 0 1]^-1 = [Rᵀ -Rᵀt; 0 1], written out here. */
function inverseRigid(T: Mat4Rows): Mat4Rows {
  const Rt = [0, 1, 2].map((i) => [0, 1, 2].map((j) => T[j][i]));
  const t = [T[0][3], T[1][3], T[2][3]];
  const rows = Rt.map((r) => [...r, -(r[0] * t[0] + r[1] * t[1] + r[2] * t[2])]);
  return [...rows, [0, 0, 0, 1]] as Mat4Rows;
}

describe('checkLoadOptions', () => {
  it('fills the defaults and keeps valid values', () => {
    expect(checkLoadOptions({})).toEqual({ device: 'auto', dtype: 'fp32', threads: undefined });
    expect(checkLoadOptions({ device: 'cpu', dtype: 'q8', threads: 3 })).toEqual({
      device: 'cpu',
      dtype: 'q8',
      threads: 3,
    });
  });

  it('refuses a device outside the allowed list, a bad dtype and bad threads with invalid-argument', () => {
    const e = invalid(() => checkLoadOptions({ device: 'cpu' }, ['auto', 'webgpu', 'wasm']));
    expect(e.code).toBe('invalid-argument');
    expect(e.message).toBe(`device must be one of 'auto', 'webgpu', 'wasm', got "cpu"`);
    expect(invalid(() => checkLoadOptions({ dtype: 'int4' as never })).message).toMatch(/^dtype must be/);
    expect(invalid(() => checkLoadOptions({ threads: 1.5 })).message).toMatch(/^threads must be a positive integer/);
  });
});

describe('checkLive', () => {
  it('throws disposed only for a disposed model', () => {
    expect(() => checkLive(false)).not.toThrow();
    const e = invalid(() => checkLive(true));
    expect(e.code).toBe('disposed');
  });
});

describe('relativePoseResult', () => {
  it('carries both heads, shapes and what ran, with the heads disagreement computed from them', () => {
    const T_1from2 = yawPose(10, [1, 0, 0]);
    // The view-1 head: the inverse of a pose 3 degrees further round the same axis, same translation direction.
    const T_2from1 = inverseRigid(yawPose(13, [2, 0, 0]));
    const timingsMs = { prepare: 1, encode1: 2, encode2: 3, decode: 4, total: 10 };
    const r = relativePoseResult(
      { T_1from2, T_2from1, inputShape1: [224, 224], inputShape2: [384, 512] },
      { resolution: 224, device: 'wasm', dtype: 'q8' },
      timingsMs,
    );
    expect(Object.keys(r)).toEqual([
      'T_1from2',
      'T_2from1',
      'headDisagreementDeg',
      'inputShape1',
      'inputShape2',
      'resolution',
      'device',
      'dtype',
      'timingsMs',
    ]);
    expect(r.T_1from2).toBe(T_1from2);
    expect(r.T_2from1).toBe(T_2from1);
    expect(r.headDisagreementDeg.rotationDeg).toBeCloseTo(3, 9);
    expect(r.headDisagreementDeg.translationDeg).toBeCloseTo(0, 6);
    expect([r.inputShape1, r.inputShape2, r.resolution, r.device, r.dtype]).toEqual([
      [224, 224],
      [384, 512],
      224,
      'wasm',
      'q8',
    ]);
    expect(r.timingsMs).toBe(timingsMs);
  });
});
