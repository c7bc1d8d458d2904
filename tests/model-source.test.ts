import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { ModelSourceError, modelSourceOf, pickCheckpointFiles, resolveLocalFiles } from '../web/worker/model-source.ts';
import { smallModelDir } from './support/paths.ts';

const file = (name: string, bytes: Uint8Array | string = 'x') => new File([bytes as BlobPart], name);
const golden = () => new Uint8Array(readFileSync(join(smallModelDir, 'model.safetensors')));
const goldenConfig = () => readFileSync(join(smallModelDir, 'config.json'), 'utf8');

describe('local checkpoint files', () => {
  it('picks the checkpoint and the optional config.json', () => {
    const w = file('model.safetensors');
    const c = file('config.json');
    expect(pickCheckpointFiles([c, w])).toEqual({ weights: w, config: c });
    expect(pickCheckpointFiles([w])).toEqual({ weights: w, config: null });
    const pth = file('Reloc3r-512.pth');
    expect(pickCheckpointFiles([pth, file('notes.txt')]).weights).toBe(pth);
    expect(() => pickCheckpointFiles([])).toThrow(ModelSourceError);
    expect(() => pickCheckpointFiles([c])).toThrow(/only a config.json/);
    expect(() => pickCheckpointFiles([w, pth])).toThrow(/open one checkpoint file/);
  });

  it('reads the golden checkpoint header and config without loading the weights', async () => {
    const r = await resolveLocalFiles([file('model.safetensors', golden()), file('config.json', goldenConfig())]);
    expect(r.index.format).toBe('safetensors');
    expect(r.index.tensors.size).toBe(102);
    expect(r.configFrom).toBe('config.json');
    expect(r.config.encEmbedDim).toBe(128);
    expect(r.weightsUrl).toMatch(/^blob:/);
    expect(r.weightsBytes).toBe(golden().byteLength);
    expect(r.origin).toBe('model.safetensors + config.json');
    r.revoke();
    const alone = await resolveLocalFiles([file('model.safetensors', golden())]);
    expect(alone.configFrom).toBe('defaults');
    expect(alone.notices.join(' ')).toContain('official Reloc3r architecture is assumed');
    alone.revoke();
  });

  it('says clearly when a file is not a checkpoint or the config is not JSON', async () => {
    await expect(resolveLocalFiles([file('model.safetensors', '<!doctype html><html>502</html>')])).rejects.toThrow(/is not a Reloc3r checkpoint/);
    await expect(resolveLocalFiles([file('model.safetensors', golden()), file('config.json', '{oops')])).rejects.toThrow(/config.json is not valid JSON/);
  });
});

describe('model server setting', () => {
  it('hub endpoint vs plain folder', () => {
    expect(modelSourceOf({ kind: 'hub', url: 'https://hf-mirror.com' })).toEqual({ endpoint: 'https://hf-mirror.com' });
    expect(modelSourceOf({ kind: 'folder', url: 'http://127.0.0.1:8000/r224' })).toEqual({ baseUrl: 'http://127.0.0.1:8000/r224' });
    expect(modelSourceOf({ kind: 'hub', url: ' ' })).toEqual({});
  });
});
