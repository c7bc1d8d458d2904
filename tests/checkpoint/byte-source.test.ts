import { describe, expect, it } from 'vitest';
import { bytesSource, freeOwned, readOwned, type ByteSource } from '../../src/checkpoint/byte-source.ts';

describe('readOwned', () => {
  const file = Uint8Array.from({ length: 23 }, (_, i) => i * 7);

  it('copies the range into a buffer of its own, reading pieces of at most pieceBytes', async () => {
    const reads: [number, number][] = [];
    const source: ByteSource = {
      size: file.byteLength,
      read: async (offset, length) => {
        reads.push([offset, length]);
        return file.subarray(offset, offset + length);
      },
    };
    const got = await readOwned(source, 3, 15, 'weights', 4);
    expect([...got]).toEqual([...file.subarray(3, 18)]);
    expect(got.buffer).not.toBe(file.buffer);
    expect(got.byteOffset).toBe(0);
    expect(got.buffer.byteLength).toBe(15);
    expect(reads).toEqual([
      [3, 4],
      [7, 4],
      [11, 4],
      [15, 3],
    ]);
  });

  it('names what was read when the source ends early', async () => {
    await expect(readOwned(bytesSource(file), 20, 8, 'weights', 4)).rejects.toThrow(
      /weights: read 3 of 4 bytes at offset 20/,
    );
  });

  it('freeOwned leaves the source bytes alone and empties the owned copy where the engine can detach', async () => {
    const got = await readOwned(bytesSource(file), 0, 8, 'weights');
    freeOwned(got);
    expect(file[1]).toBe(7);
    const canDetach = typeof (ArrayBuffer.prototype as { transfer?: unknown }).transfer === 'function';
    expect(got.byteLength).toBe(canDetach ? 0 : 8);
  });
});
