import { describe, expect, it } from 'vitest';
import { byteProgressOf } from '../../src/weights/byte-progress.ts';
import type { DownloadProgress } from '../../src/weights/download.ts';

const download: DownloadProgress = {
  url: 'https://example.test/m/model.safetensors',
  loaded: 300,
  total: 1200,
  fraction: 0.25,
  percent: 25,
  bytesPerSecond: 150,
  etaSeconds: 6,
  resumedFrom: 100,
  attempt: 2,
  done: false,
  retry: { inSeconds: 3, reason: 'HTTP 503', nextAttempt: 3, maxAttempts: 5 },
};

describe('byteProgressOf (the one ByteProgress of the API, the CLI and the download)', () => {
  it("keeps a download's byte fields and its retry countdown under the file's name, and nothing else", () => {
    expect(byteProgressOf(download, 'model.safetensors')).toStrictEqual({
      file: 'model.safetensors',
      loaded: 300,
      total: 1200,
      percent: 25,
      bytesPerSecond: 150,
      etaSeconds: 6,
      resumedFrom: 100,
      attempt: 2,
      done: false,
      retry: { inSeconds: 3, reason: 'HTTP 503', nextAttempt: 3, maxAttempts: 5 },
    });
  });

  it('a record without a retry (a derived copy) gets retry null', () => {
    const { retry: _retry, ...noRetry } = download;
    expect(byteProgressOf({ ...noRetry, done: true }, 'model.safetensors').retry).toBeNull();
  });
});
