/**
 * src/worker/thread-calibration.ts with fake workers (fabricated timings, no timing here): one worker per
 * candidate, in order, each terminated; progress; a failing candidate rejects with its thread count; cancel;
 * the stored result holds only for its key and survives bad storage.
 */
import { describe, expect, it } from 'vitest';
import type { CalibrationEvent, CalibrationRequest } from '../../src/worker/calibration-protocol.ts';
import {
  CALIBRATION_STORAGE_KEY,
  CalibrationError,
  loadCalibration,
  runThreadCalibration,
  saveCalibration,
  type CalibrationProgress,
} from '../../src/worker/thread-calibration.ts';

class FakeWorker {
  onmessage: ((ev: MessageEvent<CalibrationEvent>) => void) | null = null;
  onerror: ((ev: ErrorEvent) => void) | null = null;
  terminated = false;
  received: CalibrationRequest[] = [];
  constructor(private readonly answer: (req: CalibrationRequest) => CalibrationEvent[]) {}
  postMessage(req: CalibrationRequest): void {
    this.received.push(req);
    queueMicrotask(() => {
      for (const e of this.answer(req)) this.onmessage?.({ data: e } as MessageEvent<CalibrationEvent>);
    });
  }
  terminate(): void {
    this.terminated = true;
  }
}

const measured = (req: CalibrationRequest, fp32Ms: number, q8Ms: number): CalibrationEvent => ({
  type: 'measured',
  timing: { threads: req.threads, fp32Ms, q8Ms, ortThreads: req.threads },
  ortVersion: '1.31.1',
  sharedArrayBuffer: true,
});

function fakes(answer: (req: CalibrationRequest) => CalibrationEvent[]) {
  const workers: FakeWorker[] = [];
  return { workers, createWorker: () => workers[workers.push(new FakeWorker(answer)) - 1] as unknown as Worker };
}

const memory = () => {
  const data = new Map<string, string>();
  return { data, getItem: (k: string) => data.get(k) ?? null, setItem: (k: string, v: string) => void data.set(k, v) };
};

describe('runThreadCalibration', () => {
  it('measures each candidate in its own worker, terminates it, reports progress and its own cost', async () => {
    const f = fakes((req) => [
      { type: 'status', message: `${req.threads}: timing` },
      measured(req, 200 / req.threads, 80),
    ]);
    const progress: CalibrationProgress[] = [];
    let clock = 1000;
    const result = await runThreadCalibration({
      candidates: [1, 2, 4],
      key: 'k',
      createWorker: f.createWorker,
      onProgress: (p) => progress.push({ ...p, timings: [...p.timings] }),
      now: () => (clock += 500),
    });
    expect(f.workers.map((w) => w.received)).toEqual(
      [1, 2, 4].map((threads) => [{ type: 'calibrate', threads, warmup: 1, runs: 3 }]),
    );
    expect(f.workers.every((w) => w.terminated)).toBe(true);
    expect(result.timings.map((t) => [t.threads, t.fp32Ms])).toEqual([
      [1, 200],
      [2, 100],
      [4, 50],
    ]);
    expect(result.key).toBe('k');
    expect(result.costMs).toBe(500);
    expect(progress.map((p) => [p.done, p.message])).toContainEqual([1, '2: timing']);
    expect(progress.at(-1)).toMatchObject({ done: 3, total: 3, message: 'calibration done' });
  });

  it('a failing candidate rejects with a message naming its thread count', async () => {
    const f = fakes((req) =>
      req.threads === 2 ? [{ type: 'error', message: 'out of memory' }] : [measured(req, 1, 1)],
    );
    await expect(runThreadCalibration({ candidates: [1, 2], key: 'k', createWorker: f.createWorker })).rejects.toThrow(
      new CalibrationError('2 threads: out of memory'),
    );
    expect(f.workers.every((w) => w.terminated)).toBe(true);
  });

  it('cancel terminates the running worker', async () => {
    const controller = new AbortController();
    const f = fakes(() => []); // never answers
    const run = runThreadCalibration({
      candidates: [1],
      key: 'k',
      createWorker: f.createWorker,
      signal: controller.signal,
    });
    await Promise.resolve();
    controller.abort();
    await expect(run).rejects.toThrow('calibration cancelled');
    expect(f.workers[0].terminated).toBe(true);
  });
});

describe('stored calibration', () => {
  const calibration = {
    key: 'machine-a',
    timings: [{ threads: 1, fp32Ms: 137, q8Ms: 60, ortThreads: 1 }],
    costMs: 4200,
    measuredAt: '2026-12-16T18:00:00.000Z',
  };

  it('round-trips for its key only', () => {
    const s = memory();
    saveCalibration(s, calibration);
    expect(loadCalibration(s, 'machine-a')).toEqual(calibration);
    expect(loadCalibration(s, 'machine-b')).toBeNull();
  });

  it('ignores unreadable or malformed entries and a storage that throws', () => {
    const s = memory();
    for (const bad of [
      'not json',
      '[]',
      JSON.stringify({ ...calibration, timings: [] }),
      JSON.stringify({ ...calibration, timings: [{ threads: '1' }] }),
    ]) {
      s.data.set(CALIBRATION_STORAGE_KEY, bad);
      expect(loadCalibration(s, 'machine-a')).toBeNull();
    }
    const broken = {
      getItem: (): string => {
        throw new Error('denied');
      },
      setItem: (): void => {
        throw new Error('quota');
      },
    };
    expect(loadCalibration(broken, 'machine-a')).toBeNull();
    expect(() => saveCalibration(broken, calibration)).not.toThrow();
  });
});
