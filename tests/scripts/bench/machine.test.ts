/** scripts/bench/machine.ts (machine description, /proc memory figures) and scripts/bench/checkpoint.ts (layout check). */
import { spawn } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, statSync, truncateSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { DEFAULT_RELOC3R_CONFIG } from '../../../src/model/config.ts';
import { randomCheckpointLayout } from '../../../src/bench/random-checkpoint.ts';
import { benchCacheDir, checkOfficialLayout, ensureRandomCheckpoint } from '../../../scripts/bench/checkpoint.ts';
import {
  machineInfo,
  peakRssMb,
  processTree,
  pssKb,
  sampleTreeMemory,
  withSamplingPaused,
} from '../../../scripts/bench/machine.ts';
import { goldenDir, repoRoot, smallModelDir } from '../../support/paths.ts';

const dir = mkdtempSync(join(tmpdir(), 'reloc3r-bench-test-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

describe('machine', () => {
  it('describes CPU, cores, RAM, OS, Node and the ORT versions in node_modules', () => {
    const m = machineInfo(repoRoot);
    expect(m.logicalCores).toBeGreaterThan(0);
    expect(m.ramGiB).toBeGreaterThan(0);
    expect(m.node).toBe(process.version);
    // The exact pins of package.json (npm ci installs them) against what machineInfo reads from node_modules;
    // onnxruntime-node is a dev dependency of this repository (an optional peer of the package).
    const pkg = JSON.parse(readFileSync(join(repoRoot, 'package.json'), 'utf8')) as Record<
      'dependencies' | 'devDependencies',
      Record<string, string>
    >;
    const pins = { ...pkg.devDependencies, ...pkg.dependencies };
    expect(m.onnxruntimeNode).toBe(pins['onnxruntime-node']);
    expect(m.onnxruntimeWeb).toBe(pins['onnxruntime-web']);
    expect(m.cpu.length).toBeGreaterThan(0);
  });

  it('reads peak RSS and PSS from /proc, and finds child processes in the tree', async () => {
    expect(peakRssMb()).toBeGreaterThan(10);
    expect(pssKb([process.pid]).get(process.pid)).toBeGreaterThan(1000);
    expect(pssKb([2 ** 22 + 12345]).size).toBe(0); // no such process: skipped
    const child = spawn(
      process.execPath,
      ['-e', 'const a = Buffer.alloc(64 << 20, 1); setTimeout(() => a.length, 3000)'],
      { stdio: 'ignore' },
    );
    try {
      await new Promise((r) => setTimeout(r, 800));
      expect(processTree(process.pid)).toContain(child.pid);
      const sampler = sampleTreeMemory(process.pid, { intervalMs: 50, include: (cmd) => cmd.includes('Buffer.alloc') });
      await new Promise((r) => setTimeout(r, 300));
      const mem = sampler.stop();
      // Only the child matched: its 64 MiB buffer is resident.
      expect(mem.totalPeakMb).toBeGreaterThanOrEqual(60);
      expect(mem.totalPeakMb).toBeLessThan(400);
    } finally {
      child.kill();
    }
  });

  it('takes no samples while withSamplingPaused runs, and one from each running sampler when it ends', async () => {
    const sleep = (ms: number) => new Promise((r) => setTimeout(r, ms));
    const a = sampleTreeMemory(process.pid, { intervalMs: 20 });
    const b = sampleTreeMemory(process.pid, { intervalMs: 20 });
    await sleep(150); // both sample freely: several each
    const stopped = sampleTreeMemory(process.pid, { intervalMs: 20 });
    const stoppedCount = stopped.stop().samples;
    // Nested pauses: sampling resumes only when the outer one ends.
    const inner = await withSamplingPaused(async () => {
      await withSamplingPaused(() => sleep(100));
      await sleep(150);
      return 'done';
    });
    expect(inner).toBe('done');
    const afterPause = [a, b].map((s) => s.stop().samples);
    // No interval sample during the 250 ms pause: each has what it took before (>= 3 at 20 ms in 150 ms), plus the
    // one at the pause's end and the one at stop(); a stopped sampler is not asked again.
    for (const n of afterPause) {
      expect(n).toBeGreaterThanOrEqual(3);
      expect(n).toBeLessThan(150 / 20 + 5);
    }
    expect(stoppedCount).toBe(2);
    await expect(withSamplingPaused(() => Promise.reject(new Error('run failed')))).rejects.toThrow('run failed');
  });
});

describe('checkpoint', () => {
  it('benchCacheDir honours RELOC3R_BENCH_DIR', () => {
    expect(benchCacheDir({ RELOC3R_BENCH_DIR: '/x/y' })).toBe('/x/y');
    expect(benchCacheDir({})).toBe(join(tmpdir(), 'reloc3r-bench'));
  });

  it('checkOfficialLayout accepts the official layout (checked against keys-reloc3r-full.txt) and rejects another architecture', async () => {
    const layout = randomCheckpointLayout({ ...DEFAULT_RELOC3R_CONFIG });
    const file = join(dir, 'layout.safetensors');
    writeFileSync(file, layout.header);
    truncateSync(file, layout.size); // sparse: the header is all that is read
    const keys = join(goldenDir, 'keys-reloc3r-full.txt');
    expect(await checkOfficialLayout(file, keys)).toEqual({ tensors: 606, dtypes: ['F32'], comparedWith: keys });
    await expect(checkOfficialLayout(join(smallModelDir, 'model.safetensors'))).rejects.toThrow(
      /does not have the official keys and shapes/,
    );
  });

  it("ensureRandomCheckpoint reuses a file that is exactly the generator's (size and header), per order", async () => {
    const bench = join(dir, 'bench');
    const layout = randomCheckpointLayout({ ...DEFAULT_RELOC3R_CONFIG }, { order: 'name' });
    const file = join(bench, 'random-full-name', 'model.safetensors');
    mkdirSync(dirname(file), { recursive: true });
    writeFileSync(file, layout.header);
    truncateSync(file, layout.size);
    const before = statSync(file).mtimeMs;
    const logs: string[] = [];
    const got = await ensureRandomCheckpoint({ order: 'name', dir: bench, log: (m) => logs.push(m) });
    expect(got).toMatchObject({ file, madeS: 0 });
    expect(got.how).toContain('name order');
    expect(statSync(file).mtimeMs).toBe(before);
    expect(logs).toEqual([]);
  });
});
