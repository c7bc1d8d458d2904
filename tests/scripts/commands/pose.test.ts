import { spawnSync } from 'node:child_process';
import { copyFileSync, mkdtempSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { readNpy } from '../../support/npy.ts';
import { smallModelDir } from '../../support/paths.ts';
import { expectOneLineError } from '../../support/run-cli.ts';

const img = (name: string) => join(smallModelDir, 'images', name);

function pose(...args: string[]) {
  return spawnSync(process.execPath, ['bin/reloc3r.mjs', 'pose', ...args], {
    encoding: 'utf8',
    env: { ...process.env, RELOC3R_CACHE: mkdtempSync(join(tmpdir(), 'r3-cache-')) },
  });
}

function maxDiff(rows: number[][], golden: Float64Array): number {
  return Math.max(...rows.flat().map((v, i) => Math.abs(v - golden[i])));
}

describe('reloc3r pose', () => {
  it.each([
    ['224', 'case-224'],
    ['512', 'case-512x384'],
  ])('reproduces the golden poses at --res %s (both heads, 2e-3 per entry)', (res, folder) => {
    const r = pose(img('view1.png'), img('view2.png'), '--model', smallModelDir, '--res', res, '--json');
    expect(r.stderr).toBe('');
    expect(r.status).toBe(0);
    const lines = r.stdout.trim().split('\n');
    expect(lines).toHaveLength(1);
    const out = JSON.parse(lines[0]) as Record<string, unknown>;
    const T_1from2 = out.T_1from2 as number[][];
    const T_2from1 = out.T_2from1 as number[][];
    const g12 = readNpy(join(smallModelDir, folder, 'pose2_view2_head_2to1.npy')).data;
    const g21 = readNpy(join(smallModelDir, folder, 'pose1_view1_head_1to2.npy')).data;
    expect(maxDiff(T_1from2, g12)).toBeLessThan(2e-3);
    expect(maxDiff(T_2from1, g21)).toBeLessThan(2e-3);
    const shape = readNpy(join(smallModelDir, folder, 'true_shape1.npy')).data;
    expect(out.inputShape1).toEqual(Array.from(shape));
    expect(out).toMatchObject({
      resolution: Number(res),
      dtype: 'fp32',
      backend: 'onnxruntime-node/cpu',
      config: 'config.json',
    });
    expect(Object.keys(out.timingsMs as object)).toEqual(
      expect.arrayContaining(['encode1', 'encode2', 'decode', 'total']),
    );
  });

  it('--runtime web runs onnxruntime-web WASM in Node and reproduces the golden poses at 224 (2e-3)', () => {
    const r = pose(
      img('view1.png'),
      img('view2.png'),
      '--model',
      smallModelDir,
      '--res',
      '224',
      '--runtime',
      'web',
      '--json',
    );
    expect(r.status, r.stderr).toBe(0);
    const out = JSON.parse(r.stdout) as { T_1from2: number[][]; T_2from1: number[][]; backend: string };
    expect(out.backend).toBe('onnxruntime-web/wasm');
    expect(
      maxDiff(out.T_1from2, readNpy(join(smallModelDir, 'case-224', 'pose2_view2_head_2to1.npy')).data),
    ).toBeLessThan(2e-3);
    expect(
      maxDiff(out.T_2from1, readNpy(join(smallModelDir, 'case-224', 'pose1_view1_head_1to2.npy')).data),
    ).toBeLessThan(2e-3);
  });

  it('--dtype fp16 converts the weights once into the cache and stays within 2e-3 of the golden poses', () => {
    const cache = mkdtempSync(join(tmpdir(), 'r3-cache-'));
    const run = () =>
      spawnSync(
        process.execPath,
        [
          'bin/reloc3r.mjs',
          'pose',
          img('view1.png'),
          img('view2.png'),
          '--model',
          smallModelDir,
          '--res',
          '224',
          '--dtype',
          'fp16',
          '--json',
        ],
        {
          encoding: 'utf8',
          env: { ...process.env, RELOC3R_CACHE: cache },
        },
      );
    const first = run();
    expect(first.status).toBe(0);
    expect(first.stderr).toMatch(/fp16 copy written: 102 tensors/);
    const out = JSON.parse(first.stdout) as {
      T_1from2: number[][];
      dtype: string;
      weightDtypes: string[];
      computeType: string;
    };
    expect(out).toMatchObject({ dtype: 'fp16', weightDtypes: ['F16'], computeType: 'float32' });
    const golden = readNpy(join(smallModelDir, 'case-224', 'pose2_view2_head_2to1.npy')).data;
    const err = maxDiff(out.T_1from2, golden);
    expect(err).toBeLessThan(2e-3);
    expect(err).toBeGreaterThan(0);
    const second = run();
    expect(second.status).toBe(0);
    expect(second.stderr).not.toMatch(/fp16 copy written/);
    expect(JSON.parse(second.stdout).T_1from2).toEqual(out.T_1from2);
  });

  it('accepts a portrait and a landscape photo in one pair at 512', () => {
    const r = pose(img('view1.png'), img('view2_portrait.png'), '--model', smallModelDir, '--json');
    expect(r.status).toBe(0);
    const out = JSON.parse(r.stdout) as { inputShape1: number[]; inputShape2: number[] };
    expect(out.inputShape1).toEqual([384, 512]);
    expect(out.inputShape2).toEqual([512, 384]);
  });

  it('prints a human summary without --json', () => {
    const r = pose(img('view1.png'), img('view2.png'), '--model', join(smallModelDir, 'model.safetensors'));
    expect(r.status).toBe(0);
    expect(r.stdout).toMatch(/rotation\s+\d+\.\d+ deg about axis/);
    expect(r.stdout).toMatch(/heads agree/);
  });

  it('missing image file: one clear line, non-zero exit', () => {
    expectOneLineError(pose('/nonexistent/a.jpg', img('view2.png'), '--model', smallModelDir), /a\.jpg/);
  });

  it('a file that is not an image', () => {
    const dir = mkdtempSync(join(tmpdir(), 'r3-pose-'));
    writeFileSync(join(dir, 'notes.jpg'), 'this is text, not a JPEG');
    expectOneLineError(pose(join(dir, 'notes.jpg'), img('view2.png'), '--model', smallModelDir), /notes\.jpg/);
  });

  it('a checkpoint that is not safetensors', () => {
    expectOneLineError(
      pose(img('view1.png'), img('view2.png'), '--model', img('view1.png')),
      /view1\.png is not a Reloc3r checkpoint: neither a safetensors file nor a torch \.pth/,
    );
  });

  it('a checkpoint whose architecture does not match its config', () => {
    const dir = mkdtempSync(join(tmpdir(), 'r3-pose-'));
    copyFileSync(join(smallModelDir, 'model.safetensors'), join(dir, 'model.safetensors'));
    // No config.json: the official (full-size) defaults expect other shapes.
    expectOneLineError(pose(img('view1.png'), img('view2.png'), '--model', dir), /shape|missing|expected/i);
  });

  it('missing model, wrong --res, wrong --dtype, wrong --runtime, one image', () => {
    expectOneLineError(
      pose(img('view1.png'), img('view2.png'), '--model', '/nonexistent/model.safetensors'),
      /no such checkpoint/,
    );
    expectOneLineError(
      pose(img('view1.png'), img('view2.png'), '--model', smallModelDir, '--res', '300'),
      /--res must be 224 or 512/,
    );
    expectOneLineError(
      pose(img('view1.png'), img('view2.png'), '--model', smallModelDir, '--dtype', 'int8'),
      /--dtype must be fp32, fp16 or q8, got 'int8'/,
    );
    expectOneLineError(
      pose(img('view1.png'), img('view2.png'), '--model', smallModelDir, '--runtime', 'wasm'),
      /--runtime must be node or web, got 'wasm'/,
    );
    expectOneLineError(pose(img('view1.png'), '--model', smallModelDir), /expected two images/);
    expectOneLineError(pose(img('view1.png'), img('view2.png')), /--model is required/);
  });
});
