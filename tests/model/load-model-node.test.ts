/**
 * loadModelNode on onnxruntime-node: the graphs loaded by path beside a link to the checkpoint (golden parity, fp16
 * and q8 copies), the range-reader fallback when the hard link fails, and no temp files left behind.
 */
import { mkdtemp, readdir, rm } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { loadModelNode, type LoadedNodeModel } from '../../src/model/load-model-node.ts';
import type { Reloc3rModel } from '../../src/model/reloc3r-model.ts';
import type { LinkFs } from '../../src/model/runtime/linked-weights-node.ts';
import { NodeWeightsCache } from '../../src/weights/cache-node.ts';
import type { CheckpointSource } from '../../src/weights/checkpoint-source-node.ts';
import { fp16CopyOf, q8CopyOf } from '../../src/weights/fp16-copy-node.ts';
import { transformFromHead } from '../../src/geometry/head-pose.ts';
import { GOLDEN_CASES, type GoldenCase, loadGoldenCase, maxAbsDiff } from '../support/reloc3r-golden.ts';
import { readGolden } from '../support/small-model.ts';
import { smallModelDir } from '../support/paths.ts';

const source: CheckpointSource = {
  weightsPath: join(smallModelDir, 'model.safetensors'),
  configJson: JSON.parse(new TextDecoder().decode(await readGolden('config.json'))) as unknown,
  label: 'reloc3r-small',
  notice: null,
};
const exdev = (): Promise<void> =>
  Promise.reject(Object.assign(new Error('EXDEV: cross-device link'), { code: 'EXDEV' }));

let golden: GoldenCase;
let scratch: string;
const loaded: LoadedNodeModel[] = [];

async function load(src: CheckpointSource, fs?: LinkFs, weightsBy?: 'link' | 'ranges'): Promise<LoadedNodeModel> {
  const tmpParent = await mkdtemp(join(scratch, 'parent-'));
  const l = await loadModelNode(src, { numThreads: 1, weightsBy, link: { fs, tmpParent } });
  loaded.push(l);
  expect(await readdir(tmpParent)).toEqual([]); // every session's temp folder is gone once it exists
  return l;
}

async function raw(model: Reloc3rModel): Promise<number[][]> {
  const [i1, i2] = golden.images;
  const out = await model.decode(
    await model.encode(i1.data, i1.height, i1.width),
    await model.encode(i2.data, i2.height, i2.width),
  );
  return [out.view1, out.view2].map((h) => [...h.rot9, ...h.t]);
}

beforeAll(async () => {
  golden = await loadGoldenCase(
    GOLDEN_CASES.find((c) => c.name === 'case-224-vs-512x384')!,
    readGolden,
  );
  scratch = await mkdtemp(join(tmpdir(), 'reloc3r-load-test-'));
});
afterAll(async () => {
  await Promise.all(loaded.map((l) => l.model.dispose()));
  await rm(scratch, { recursive: true, force: true });
});

describe('loadModelNode by path (onnxruntime-node)', () => {
  it('hard-links the checkpoint and matches every golden case (raw outputs and poses) within 1e-5', async () => {
    const l = await load(source);
    expect(l.weightsVia).toBe('hard-link');
    expect(l.linkFallbackReason).toBeNull();
    expect(l.model.info.layout).toBe('whole-file');
    for (const spec of GOLDEN_CASES) {
      const c = await loadGoldenCase(spec, readGolden);
      const [i1, i2] = c.images;
      const out = await l.model.decode(
        await l.model.encode(i1.data, i1.height, i1.width),
        await l.model.encode(i2.data, i2.height, i2.width),
      );
      [out.view1, out.view2].forEach((h, v) => {
        expect(maxAbsDiff(h.rot9, c.rot9[v]), spec.name).toBeLessThanOrEqual(1e-5);
        expect(maxAbsDiff(h.t, c.t[v]), spec.name).toBeLessThanOrEqual(1e-5);
        expect(maxAbsDiff(transformFromHead(h.rot9, h.t).flat(), c.poses[v]), spec.name).toBeLessThanOrEqual(1e-5);
      });
    }
  });

  it('builds the cross-attention probe session later through a fresh link', async () => {
    const l = await load(source);
    const [i1, i2] = golden.images;
    const maps = await l.model.crossAttention(
      await l.model.encode(i1.data, i1.height, i1.width),
      await l.model.encode(i2.data, i2.height, i2.width),
      [0],
    );
    expect(maps.q1.length).toBeGreaterThan(0);
    expect(maps.q1.every(Number.isFinite)).toBe(true);
  });

  it('falls back to the range reader when no link can be made, says why, same outputs', async () => {
    const linked = await load(source);
    const ranges = await load(source, { link: exdev });
    expect(ranges.weightsVia).toBe('range-reader');
    expect(ranges.model.info.layout).toBe('ranges');
    expect(ranges.linkFallbackReason).toMatch(/cannot hard-link .*model\.safetensors beside the graph: EXDEV/);
    expect(maxAbsDiff((await raw(ranges.model)).flat(), (await raw(linked.model)).flat())).toBe(0);
  });

  it.each(['fp16', 'q8'] as const)(
    "loads the cached %s copy by path with the range reader's outputs",
    async (dtype) => {
      const cache = new NodeWeightsCache(join(scratch, `cache-${dtype}`));
      const copy = await (dtype === 'fp16' ? fp16CopyOf(source, { cache }) : q8CopyOf(source, { cache }));
      const byPath = await load(copy);
      const byRanges = await load(copy, undefined, 'ranges');
      expect([byPath.weightsVia, byRanges.weightsVia]).toEqual(['hard-link', 'range-reader']);
      expect(byPath.model.info.weightDtypes).toContain(dtype === 'fp16' ? 'F16' : 'I8');
      expect(maxAbsDiff((await raw(byPath.model)).flat(), (await raw(byRanges.model)).flat())).toBeLessThanOrEqual(
        1e-6,
      );
    },
  );
});
