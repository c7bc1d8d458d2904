import { describe, expect, it } from 'vitest';
import { OnDemandBytes } from '../../../src/model/runtime/external-data-on-demand.ts';

const file = Uint8Array.from({ length: 64 }, (_, i) => (i * 7) & 255);

describe('OnDemandBytes: a Uint8Array whose ranges are read when ORT asks for them', () => {
  it('passes for a Uint8Array of the part size and reads each range at the moment subarray is called', () => {
    const calls: [number, number][] = [];
    const bytes = new OnDemandBytes(40, (offset, length) => {
      calls.push([offset, length]);
      return file.slice(10 + offset, 10 + offset + length);
    });
    expect(bytes).toBeInstanceOf(Uint8Array);
    expect(bytes.byteLength).toBe(40);
    expect(calls).toEqual([]);
    expect([...bytes.subarray(4, 12)]).toEqual([...file.slice(14, 22)]);
    expect([...bytes.subarray(30)]).toEqual([...file.slice(40, 50)]);
    expect(calls).toEqual([
      [4, 8],
      [30, 10],
    ]);
  });

  it('keeps the first failed read for the error message and refuses a short read', () => {
    const failing = new OnDemandBytes(16, () => {
      throw new Error('the file went away');
    });
    expect(() => failing.subarray(0, 8)).toThrow('the file went away');
    expect(() => failing.subarray(8, 16)).toThrow('the file went away');
    expect((failing.readError as Error).message).toBe('the file went away');

    const short = new OnDemandBytes(16, (offset) => file.slice(offset, offset + 3));
    expect(() => short.subarray(0, 8)).toThrow('read 3 of 8 bytes at offset 0');
    expect(short.readError).toBeInstanceOf(Error);
  });
});
