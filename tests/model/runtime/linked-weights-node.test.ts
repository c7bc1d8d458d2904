/**
 * linkedWeightsRuntime: what the session sees beside its graph, temp folders removed even when creation fails, and
 * the folders a killed process left removed by the next one.
 */
import { spawnSync } from 'node:child_process';
import { mkdir, mkdtemp, readdir, readFile, rm, stat, writeFile } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { basename, dirname, join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { LinkUnavailableError, linkedWeightsRuntime } from '../../../src/model/runtime/linked-weights-node.ts';
import { ortNodeRuntime } from '../../../src/model/runtime/ort-node.ts';
import type { InferenceSession, PathLoadingRuntime } from '../../../src/model/runtime/types.ts';

let scratch: string;
let weights: string;
beforeAll(async () => {
  scratch = await mkdtemp(join(tmpdir(), 'reloc3r-linked-test-'));
  weights = join(scratch, 'weights.bin');
  await writeFile(weights, new Uint8Array([1, 2, 3, 4]));
});
afterAll(() => rm(scratch, { recursive: true, force: true }));

const cpu = { backend: 'cpu' } as const;

describe('linkedWeightsRuntime', () => {
  it('hands ORT a graph file whose folder holds the weights hard-linked under the location name', async () => {
    const tmpParent = await mkdtemp(join(scratch, 'p-'));
    const seen: { graph: number[]; nlink: number; ino: boolean; entries: string[] }[] = [];
    const base: PathLoadingRuntime = {
      ...ortNodeRuntime,
      async createSessionFromPath(path) {
        const dir = join(path, '..');
        const linked = await stat(join(dir, 'model.safetensors'));
        seen.push({
          graph: [...(await readFile(path))],
          nlink: linked.nlink,
          ino: linked.ino === (await stat(weights)).ino,
          entries: (await readdir(dir)).sort(),
        });
        return {} as InferenceSession;
      },
    };
    const rt = linkedWeightsRuntime(base, { tmpParent });
    await rt.createSession(new Uint8Array([9, 8]), [{ path: 'model.safetensors', data: weights }], cpu);
    expect(seen).toEqual([{ graph: [9, 8], nlink: 2, ino: true, entries: ['graph.onnx', 'model.safetensors'] }]);
    expect(await readdir(tmpParent)).toEqual([]);
    expect((await stat(weights)).nlink).toBe(1);
  });

  it("removes the graph folders of dead processes at the next session, keeping live processes' and others", async () => {
    const tmpParent = await mkdtemp(join(scratch, 'p-'));
    const child = spawnSync(process.execPath, ['-e', '']);
    const dead = child.pid!;
    expect(() => process.kill(dead, 0)).toThrow(); // the child has exited and been reaped
    const kept = [
      `reloc3r-graph-${process.pid}-mine01`, // this process, another session being created
      `reloc3r-graph-${process.ppid}-alive1`, // a live process
      'reloc3r-graph-abc123', // no pid in the name
      `other-${dead}-x`,
    ];
    const stale = [`reloc3r-graph-${dead}-kill01`, `.reloc3r-graph-${dead}-kill02`];
    for (const name of [...kept, ...stale]) {
      await mkdir(join(tmpParent, name));
      await writeFile(join(tmpParent, name, 'model.safetensors'), new Uint8Array([1]));
    }
    const graphFolders: string[] = [];
    const base: PathLoadingRuntime = {
      ...ortNodeRuntime,
      async createSessionFromPath(path) {
        graphFolders.push(basename(dirname(path)));
        expect((await readdir(tmpParent)).filter((n) => stale.includes(n))).toEqual([]);
        return {} as InferenceSession;
      },
    };
    const rt = linkedWeightsRuntime(base, { tmpParent });
    await rt.createSession(new Uint8Array([1]), [{ path: 'model.safetensors', data: weights }], cpu);
    expect(graphFolders).toHaveLength(1);
    expect(graphFolders[0]).toMatch(new RegExp(`^reloc3r-graph-${process.pid}-\\w{6}$`));
    expect((await readdir(tmpParent)).sort()).toEqual([...kept].sort());
  });

  it('removes the temp folder when ORT rejects the graph', async () => {
    const tmpParent = await mkdtemp(join(scratch, 'p-'));
    const rt = linkedWeightsRuntime(ortNodeRuntime, { tmpParent });
    await expect(
      rt.createSession(new Uint8Array([1, 2, 3]), [{ path: 'model.safetensors', data: weights }], cpu),
    ).rejects.toThrow();
    expect(await readdir(tmpParent)).toEqual([]);
  });

  it('throws LinkUnavailableError and leaves nothing when the hard link fails', async () => {
    const tmpParent = await mkdtemp(join(scratch, 'p-'));
    const fail = (): Promise<void> => Promise.reject(new Error('EXDEV'));
    const rt = linkedWeightsRuntime(ortNodeRuntime, { tmpParent, fs: { link: fail } });
    await expect(rt.createSession(new Uint8Array(), [{ path: 'w', data: weights }], cpu)).rejects.toBeInstanceOf(
      LinkUnavailableError,
    );
    expect(await readdir(tmpParent)).toEqual([]);
  });

  it('throws LinkUnavailableError when no temp folder can be made', async () => {
    const rt = linkedWeightsRuntime(ortNodeRuntime, { tmpParent: join(scratch, 'missing', 'deeper') });
    await expect(rt.createSession(new Uint8Array(), [{ path: 'w', data: weights }], cpu)).rejects.toBeInstanceOf(
      LinkUnavailableError,
    );
  });

  it('refuses bytes and locations that are not plain file names', async () => {
    const rt = linkedWeightsRuntime(ortNodeRuntime, { tmpParent: scratch });
    await expect(rt.createSession(new Uint8Array(), [{ path: 'w', data: new Uint8Array(1) }], cpu)).rejects.toThrow(
      /as a path/,
    );
    await expect(rt.createSession(new Uint8Array(), [{ path: '../w', data: weights }], cpu)).rejects.toThrow(
      /plain file name/,
    );
  });
});
