import { describe, expect, it } from 'vitest';
import {
  BLOCKS_PER_224_PAIR,
  calibrationKey,
  chooseThreads,
  defaultWasmDtype,
  q8SpeedUp,
  threadCandidates,
  type ThreadTiming,
} from '../../src/worker/thread-choice.ts';

const t = (threads: number, fp32Ms: number, q8Ms: number, ortThreads = threads): ThreadTiming => ({
  threads,
  fp32Ms,
  q8Ms,
  ortThreads,
});

describe('threadCandidates', () => {
  it('powers of two up to the cores (the core count itself last), capped at 8, only 1 without isolation', () => {
    expect(threadCandidates(true, 2)).toEqual([1, 2]);
    expect(threadCandidates(true, 6)).toEqual([1, 2, 4, 6]);
    expect(threadCandidates(true, 16)).toEqual([1, 2, 4, 8]);
    expect(threadCandidates(true, 1)).toEqual([1]);
    expect(threadCandidates(true, undefined)).toEqual([1]);
    expect(threadCandidates(false, 16)).toEqual([1]);
  });
});

describe('chooseThreads', () => {
  it('takes the fastest count (this 2-core box: 2 threads 1.47x faster than 1)', () => {
    expect(chooseThreads([t(1, 137, 60), t(2, 93, 41)], 'fp32')).toBe(2);
  });

  it('takes fewer threads unless more are at least 10% faster', () => {
    const timings = [t(1, 200, 90), t(2, 110, 50), t(4, 104, 52), t(8, 101, 70)];
    expect(chooseThreads(timings, 'fp32')).toBe(2); // 110 <= 1.1 x 101
    expect(chooseThreads(timings, 'q8')).toBe(2);
    expect(chooseThreads([t(1, 100, 50), t(2, 95, 40)], 'fp32')).toBe(1);
    expect(chooseThreads([t(1, 100, 50), t(2, 95, 40)], 'q8')).toBe(2);
  });

  it('is about the timings, not their order, and ignores counts ORT did not honour', () => {
    expect(chooseThreads([t(2, 50, 30), t(1, 100, 60)], 'fp32')).toBe(2);
    // ORT fell back to 1 thread for the "2" candidate (no SharedArrayBuffer): that row says nothing about 2 threads
    expect(chooseThreads([t(1, 100, 60), t(2, 50, 30, 1)], 'fp32')).toBe(1);
    expect(chooseThreads([t(2, 50, 30, 1)], 'fp32')).toBeNull();
    expect(chooseThreads([], 'q8')).toBeNull();
    expect(chooseThreads([t(1, Number.NaN, 50), t(2, 80, 40)], 'fp32')).toBe(2);
  });
});

describe('q8SpeedUp', () => {
  it('fp32 over int8 time at one thread count', () => {
    expect(q8SpeedUp([t(1, 150, 60), t(2, 90, 45)], 2)).toBe(2);
    expect(q8SpeedUp([t(1, 150, 60)], 4)).toBeNull();
  });
});

describe('defaultWasmDtype', () => {
  it('int8 where the device reports under 8 GiB, whatever the timings', () => {
    const r = defaultWasmDtype({ deviceMemoryGiB: 4, fp32BlockMs: 10, q8BlockMs: 9 });
    expect(r.dtype).toBe('q8');
    expect(r.reason).toContain('4 GiB');
  });

  it('int8 where an fp32 pair is predicted slower than 30 s and int8 is at least 1.5x faster', () => {
    const slowBlock = 31_000 / BLOCKS_PER_224_PAIR;
    expect(defaultWasmDtype({ deviceMemoryGiB: 8, fp32BlockMs: slowBlock, q8BlockMs: slowBlock / 1.6 }).dtype).toBe(
      'q8',
    );
    expect(defaultWasmDtype({ deviceMemoryGiB: null, fp32BlockMs: slowBlock, q8BlockMs: slowBlock / 1.6 })).toEqual({
      dtype: 'q8',
      reason: 'int8 by default: measured, an fp32 224 pair would take about 31 s here and int8 is 1.6x faster',
    });
    // slow, but int8 barely faster: keep the reference
    expect(defaultWasmDtype({ deviceMemoryGiB: 8, fp32BlockMs: slowBlock, q8BlockMs: slowBlock / 1.2 }).dtype).toBe(
      'fp32',
    );
  });

  it('fp32 on a fast machine with memory, and before any calibration', () => {
    // this 2-core box: ~93 ms per block with 2 threads -> ~6 s per pair
    const fast = defaultWasmDtype({ deviceMemoryGiB: 8, fp32BlockMs: 93, q8BlockMs: 41 });
    expect(fast.dtype).toBe('fp32');
    expect(fast.reason).toMatch(/about 6 s here \(int8 2\.3x faster/);
    expect(defaultWasmDtype({ deviceMemoryGiB: null, fp32BlockMs: null, q8BlockMs: null }).dtype).toBe('fp32');
  });

  it('a full-size 224 pair is 66 block passes (48 encoder, 18 decoder-equivalent)', () => {
    expect(BLOCKS_PER_224_PAIR).toBe(66);
  });
});

describe('calibrationKey', () => {
  it('differs when the cores, the isolation, the browser or the ORT build differ', () => {
    const k = calibrationKey(2, true, 'Chrome/156', '1.31.1');
    const others = [
      calibrationKey(4, true, 'Chrome/156', '1.31.1'),
      calibrationKey(2, false, 'Chrome/156', '1.31.1'),
      calibrationKey(2, true, 'Chrome/157', '1.31.1'),
      calibrationKey(2, true, 'Chrome/156', '1.32.0'),
    ];
    expect(new Set([k, ...others]).size).toBe(5);
    expect(calibrationKey(2, true, 'Chrome/156', '1.31.1')).toBe(k);
  });
});
