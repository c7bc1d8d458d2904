import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it, vi } from 'vitest';
import { loadModelForCommand } from '../../scripts/load-model.ts';
import { smallModelDir } from '../support/paths.ts';

/** A non-terminal stderr stand-in that keeps what was written. */
function fakeStream(): { stream: NodeJS.WriteStream; written: string[] } {
  const written: string[] = [];
  const stream = { isTTY: false, write: (s: string) => written.push(s) > 0 } as unknown as NodeJS.WriteStream;
  return { stream, written };
}

const cache = mkdtempSync(join(tmpdir(), 'r3-load-model-'));
afterAll(() => {
  vi.unstubAllEnvs();
  rmSync(cache, { recursive: true, force: true });
});

describe('loadModelForCommand (the model load of reloc3r pose and localize)', () => {
  it('--runtime node --dtype q8: onnxruntime-node CPU, and one stderr line when the int8 copy is written', async () => {
    vi.stubEnv('RELOC3R_CACHE', cache);
    const { stream, written } = fakeStream();
    const reloc3r = await loadModelForCommand(smallModelDir, { runtime: 'node', dtype: 'q8', threads: 1 }, stream);
    try {
      expect([reloc3r.info.device, reloc3r.info.dtype, reloc3r.info.runtime]).toEqual([
        'cpu',
        'q8',
        'onnxruntime-node',
      ]);
      expect(written).toHaveLength(1);
      expect(written[0]).toMatch(/^q8 copy written: \d+ tensors, [\d.]+ MB\n$/);
    } finally {
      await reloc3r.dispose();
    }
  });

  it('--runtime web: onnxruntime-web WASM; a local fp32 checkpoint prints nothing', async () => {
    const { stream, written } = fakeStream();
    const reloc3r = await loadModelForCommand(smallModelDir, { runtime: 'web', dtype: 'fp32', threads: 1 }, stream);
    try {
      expect([reloc3r.info.device, reloc3r.info.dtype]).toEqual(['wasm', 'fp32']);
      expect(written).toEqual([]);
    } finally {
      await reloc3r.dispose();
    }
  });
});
