/** The stepped Node backends of `npm run bench` (scripts/bench/stepped.ts driving scripts/bench/node-backend.ts), on the small golden model. */
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { startNodeBackend } from '../../../scripts/bench/stepped.ts';
import { repoRoot, smallModelDir } from '../../support/paths.ts';

const images = ['tum-fr3-long-office-1341847980.722988.jpg', 'tum-fr3-long-office-1341847982.730674.jpg'].map((f) =>
  join(repoRoot, 'public/examples', f),
);

describe.each([
  ['node', 'onnxruntime-node', 'cpu', 'graphs by path, weights hard-linked and mapped'],
  ['web', 'onnxruntime-web', 'wasm', 'weights read by byte ranges'],
] as const)('startNodeBackend (%s)', (which, runtime, backend, weightsNote) => {
  it('creates the sessions in a child process, runs one pair per call at either size, and reports its peak RSS', async () => {
    const lines: string[] = [];
    const b = await startNodeBackend({
      repoRoot,
      which,
      checkpoint: join(smallModelDir, 'model.safetensors'),
      config: join(smallModelDir, 'config.json'),
      images,
      threads: 1,
      id: `test-${which}`,
      label: `test ${which}`,
      log: (l) => lines.push(l),
    });
    try {
      expect(b).toMatchObject({ runtime, backend, threads: 1, weightDtypes: ['F32'] });
      expect(b.sessionCreateMs).toBeGreaterThan(0);
      const p224 = await b.pair(224);
      const p512 = await b.pair(512);
      expect(p224.finite && p512.finite).toBe(true);
      expect(p224.timings.inputShape).toEqual([224, 224]);
      expect(p512.timings.inputShape).toEqual([384, 512]);
      expect(p512.timings.encoderMs).toHaveLength(2);
      const end = await b.finish();
      expect(end.memoryNote).toBe(`process peak RSS (VmHWM; ${weightsNote})`);
      expect(end.peakMemoryMb).toBeGreaterThan(50);
      expect(lines.some((l) => l.includes('sessions created'))).toBe(true);
    } finally {
      b.kill();
    }
  });
});

describe('startNodeBackend failures', () => {
  it("rejects with the child's message when the checkpoint does not fit the architecture", async () => {
    await expect(
      startNodeBackend({
        repoRoot,
        which: 'node',
        checkpoint: join(smallModelDir, 'model.safetensors'),
        images,
        threads: 1,
        id: 'bad',
        label: 'bad',
        log: () => undefined,
      }),
    ).rejects.toThrow(/^bad: /);
  });
});
