import { describe, expect, it } from 'vitest';
import {
  helpRow,
  parseKeyframesOption,
  parsePositiveInt,
  parseRes,
  parseRuntime,
  deviceForRuntime,
  parseThreads,
  requireModel,
  resolveKeyframeRefs,
} from '../../scripts/cli-options.ts';
import { thrownCliError } from '../support/run-cli.ts';

describe('--keyframes grammar (localize and eval)', () => {
  it.each([
    ['0,4', [0, 4]],
    [' 0 , 4 ', [0, 4]],
    ['first,last', ['first', 'last']],
    ['last,first', ['last', 'first']],
    ['3,last', [3, 'last']],
    ['12,007', [12, 7]],
  ])('accepts %j', (text, refs) => {
    expect(parseKeyframesOption(text)).toEqual(refs);
  });

  it.each([
    ['1', /must be two 0-based indices I,J \(or first,last\), got '1'/],
    ['1,2,3', /must be two 0-based indices/],
    ['', /must be two 0-based indices/],
    ['1,x', /'x' is not a 0-based index, 'first' or 'last'/],
    ['-1,2', /'-1' is not a 0-based index/],
    ['1.5,2', /'1.5' is not a 0-based index/],
    ['First,2', /'First' is not a 0-based index/],
  ])('rejects %j with exit code 2', (text, message) => {
    const e = thrownCliError(() => parseKeyframesOption(text));
    expect(e.exitCode).toBe(2);
    expect(e.message).toMatch(message);
  });

  it('first and last resolve against the count; indices stay as given (range checks are the caller)', () => {
    expect(resolveKeyframeRefs(['first', 'last'], 17)).toEqual([0, 16]);
    expect(resolveKeyframeRefs(['last', 2], 5)).toEqual([4, 2]);
    expect(resolveKeyframeRefs([3, 40], 5)).toEqual([3, 40]);
  });
});

describe('--threads, --res, --model', () => {
  it('--threads: a positive whole number, else a one-line error naming the option', () => {
    expect(parseThreads(undefined)).toBeUndefined();
    expect(parseThreads('2')).toBe(2);
    for (const bad of ['0', '-1', '1.5', 'x', '', ' ']) {
      expect(thrownCliError(() => parseThreads(bad)).message).toBe(
        `--threads must be a positive integer, got '${bad}'`,
      );
    }
    expect(thrownCliError(() => parsePositiveInt('0', '--max-pairs')).message).toMatch(/^--max-pairs must be/);
  });

  it('--res: 224 or 512', () => {
    expect(parseRes('224')).toBe(224);
    expect(parseRes('512')).toBe(512);
    expect(thrownCliError(() => parseRes('300')).message).toBe("--res must be 224 or 512, got '300'");
  });

  it('--model: required, exit code 2', () => {
    expect(requireModel('Reloc3r-512')).toBe('Reloc3r-512');
    const e = thrownCliError(() => requireModel(undefined));
    expect(e.exitCode).toBe(2);
    expect(e.message).toMatch(/^--model is required/);
  });
});

describe('helpRow', () => {
  it('pads the flag and wraps the text at 110 columns under its first column', () => {
    const text = Array.from({ length: 40 }, (_, i) => `word${i}`).join(' ');
    const lines = helpRow('--flag', 10, text).split('\n');
    expect(lines[0]).toMatch(/^ {2}--flag {4}word0 word1 /);
    expect(lines.length).toBeGreaterThan(1);
    for (const line of lines) expect(line.length).toBeLessThanOrEqual(110);
    for (const line of lines.slice(1)) expect(line).toMatch(/^ {12}word\d/);
    expect(lines.join(' ').replace(/\s+/g, ' ').trim()).toBe(`--flag ${text}`);
  });
});

describe('--runtime (pose, localize, visloc, eval, bench visloc)', () => {
  it('node (the default) or web, mapped to the public API device', () => {
    expect(parseRuntime(undefined)).toBe('node');
    expect(parseRuntime('node')).toBe('node');
    expect(parseRuntime('web')).toBe('web');
    expect(deviceForRuntime('node')).toBe('cpu');
    expect(deviceForRuntime('web')).toBe('wasm');
  });

  it.each(['wasm', 'Node', '', 'gpu'])('rejects %j with exit code 2', (text) => {
    const e = thrownCliError(() => parseRuntime(text));
    expect(e.exitCode).toBe(2);
    expect(e.message).toBe(`--runtime must be node or web, got '${text}'`);
  });
});
