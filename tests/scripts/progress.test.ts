import { describe, expect, it } from 'vitest';
import { loadProgressPrinter } from '../../scripts/progress.ts';
import type { ByteProgress, LoadProgress } from '../../src/api/types.ts';

/** A non-terminal stderr stand-in that keeps what was written. */
function fakeStream(): { stream: NodeJS.WriteStream; written: string[] } {
  const written: string[] = [];
  const stream = { isTTY: false, write: (s: string) => written.push(s) > 0 } as unknown as NodeJS.WriteStream;
  return { stream, written };
}

const MB = 1024 * 1024;
function bytes(loaded: number, done: boolean): ByteProgress {
  return {
    file: 'model.safetensors',
    loaded,
    total: 4 * MB,
    percent: (100 * loaded) / (4 * MB),
    bytesPerSecond: 2 * MB,
    etaSeconds: done ? 0 : 1,
    resumedFrom: 0,
    attempt: 1,
    done,
  };
}

describe('loadProgressPrinter (Reloc3r.load progress of reloc3r pose and localize)', () => {
  it('prints the finished download off a terminal, not every chunk', () => {
    const { stream, written } = fakeStream();
    const print = loadProgressPrinter(stream);
    print({ stage: 'download', message: 'downloading', bytes: bytes(2 * MB, false) });
    expect(written).toEqual([]);
    print({ stage: 'download', message: 'downloading', bytes: bytes(4 * MB, true) });
    expect(written).toEqual(['downloading model.safetensors: 4.0 MB / 4.0 MB 100.0%, 2.0 MB/s, ETA 0 s\n']);
  });

  it('says once that a derived copy was written, when its bytes are done', () => {
    const { stream, written } = fakeStream();
    const print = loadProgressPrinter(stream);
    for (const stage of ['convert-fp16', 'convert-q8'] as const) {
      print({ stage, message: `${stage} half way`, bytes: bytes(2 * MB, false) });
      print({ stage, message: `${stage} written`, bytes: bytes(4 * MB, true) });
    }
    expect(written).toEqual(['convert-fp16 written\n', 'convert-q8 written\n']);
  });

  it('says nothing for reading the checkpoint and creating the sessions', () => {
    const { stream, written } = fakeStream();
    const print = loadProgressPrinter(stream);
    const quiet: LoadProgress[] = [
      { stage: 'read-checkpoint', message: 'reading' },
      { stage: 'sessions', message: 'creating sessions' },
      { stage: 'download', message: 'no bytes yet' },
    ];
    quiet.forEach(print);
    expect(written).toEqual([]);
  });
});
