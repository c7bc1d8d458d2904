import { describe, expect, it } from 'vitest';
import { canReadSync, type SyncByteSource } from '../../src/checkpoint/byte-source.ts';
import { SessionStartTrace } from '../../src/bench/session-start.ts';

const file = Uint8Array.from({ length: 32 }, (_, i) => i);

describe('SessionStartTrace.source', () => {
  it('times asynchronous reads and passes a synchronous read through (its time is inside ORT create)', async () => {
    const source: SyncByteSource = {
      size: file.byteLength,
      read: async (o, l) => file.slice(o, o + l),
      readSync: (o, l) => file.slice(o, o + l),
    };
    const trace = new SessionStartTrace();
    const traced = trace.source(source);
    expect(canReadSync(traced)).toBe(true);
    if (!canReadSync(traced)) return;
    expect([...traced.readSync(4, 3)]).toEqual([4, 5, 6]);
    expect(trace.steps).toEqual([]);
    expect([...(await traced.read(10, 2))]).toEqual([10, 11]);
    expect(trace.steps.map((s) => [s.what, s.bytes])).toEqual([['read', 2]]);
  });

  it('gives an asynchronous-only source no synchronous read', () => {
    const traced = new SessionStartTrace().source({ size: 1, read: async () => new Uint8Array(1) });
    expect(canReadSync(traced)).toBe(false);
  });
});
