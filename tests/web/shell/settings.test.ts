import { describe, expect, it } from 'vitest';
import {
  DEFAULT_SETTINGS,
  loadSettings,
  normalizeServerUrl,
  parseSettings,
  saveSettings,
  SETTINGS_KEY,
  type StorageLike,
} from '../../../web/shell/settings.ts';

const memory = (): StorageLike & { data: Map<string, string> } => {
  const data = new Map<string, string>();
  return { data, getItem: (k) => data.get(k) ?? null, setItem: (k, v) => void data.set(k, v) };
};

describe('settings', () => {
  it('round-trips through storage', () => {
    const store = memory();
    const s = {
      ...DEFAULT_SETTINGS,
      modelChoice: 'Reloc3r-512' as const,
      server: { kind: 'folder' as const, url: 'http://127.0.0.1:9/models/r512' },
      resolution: 512 as const,
      backend: 'wasm' as const,
      frustumScale: 0.5,
    };
    saveSettings(store, s);
    expect(JSON.parse(store.data.get(SETTINGS_KEY)!)).toEqual(s);
    expect(loadSettings(store)).toEqual(s);
  });

  it('falls back to the defaults field by field for bad or missing values', () => {
    expect(parseSettings(null)).toEqual(DEFAULT_SETTINGS);
    expect(parseSettings('not json')).toEqual(DEFAULT_SETTINGS);
    expect(parseSettings('[1,2]')).toEqual(DEFAULT_SETTINGS);
    const s = parseSettings(
      JSON.stringify({
        modelChoice: 'Reloc3r-999',
        resolution: 300,
        backend: 'cuda',
        dtype: 'fp8',
        wasmThreads: 0,
        frustumScale: -1,
        server: { kind: 'x', url: 'ftp://x' },
      }),
    );
    expect(s).toEqual(DEFAULT_SETTINGS);
    expect(parseSettings(JSON.stringify({ dtype: 'fp16', modelChoice: 'local' }))).toEqual({
      ...DEFAULT_SETTINGS,
      dtype: 'fp16',
      modelChoice: 'local',
    });
  });

  it('precision and WASM threads default to auto (by measurement) and keep a manual choice', () => {
    expect(DEFAULT_SETTINGS).toMatchObject({ dtype: 'auto', wasmThreads: 'auto' });
    expect(parseSettings(JSON.stringify({ dtype: 'fp32', wasmThreads: 2 }))).toMatchObject({
      dtype: 'fp32',
      wasmThreads: 2,
    });
    for (const bad of [0, 1.5, 17, '2', null])
      expect(parseSettings(JSON.stringify({ wasmThreads: bad })).wasmThreads).toBe('auto');
  });

  it('accepts only http(s) server URLs, without trailing slashes', () => {
    expect(normalizeServerUrl(' https://hf-mirror.com/ ')).toBe('https://hf-mirror.com');
    expect(normalizeServerUrl('http://127.0.0.1:8080/a/b//')).toBe('http://127.0.0.1:8080/a/b');
    expect(normalizeServerUrl('javascript:alert(1)')).toBeNull();
    expect(normalizeServerUrl('huggingface.co')).toBeNull();
    expect(normalizeServerUrl('')).toBeNull();
  });

  it('survives a storage that throws (private mode)', () => {
    const broken: StorageLike = {
      getItem: () => {
        throw new Error('denied');
      },
      setItem: () => {
        throw new Error('quota');
      },
    };
    expect(loadSettings(broken)).toEqual(DEFAULT_SETTINGS);
    expect(() => saveSettings(broken, DEFAULT_SETTINGS)).not.toThrow();
  });
});
