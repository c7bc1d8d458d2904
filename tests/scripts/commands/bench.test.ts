/** `reloc3r bench` dispatch: subcommands, their own --help, and a clear error for an unknown one (nothing is measured). */
import { describe, expect, it } from 'vitest';
import { runCli } from '../../support/run-cli.ts';

describe('reloc3r bench', () => {
  it.each([
    [[], 'reloc3r bench [stages] [options] '],
    [['stages'], 'reloc3r bench [stages] [options] '],
    [['localize'], 'reloc3r bench localize [options]\n'],
    [['full-size'], 'reloc3r bench full-size [options]\n'],
    [['memory'], 'reloc3r bench memory [options]\n'],
    [['visloc'], 'reloc3r bench visloc [options] '],
    [['q8-deviation'], 'reloc3r bench q8-deviation --model FILE [options]\n'],
    [['int8-matmul'], 'reloc3r bench int8-matmul [options]\n'],
    [['int8-ops'], 'reloc3r bench int8-ops [options]\n'],
  ])('bench %j --help prints that subcommand usage', async (args, start) => {
    const r = await runCli('bench', ...args, '--help');
    expect(r.status).toBe(0);
    expect(r.stdout.startsWith(start), r.stdout.slice(0, 80)).toBe(true);
    expect(r.stderr).toBe('');
  });

  it('the default help lists every subcommand', async () => {
    const r = await runCli('bench', '--help');
    for (const sub of [
      'stages',
      'localize',
      'full-size',
      'memory',
      'visloc',
      'q8-deviation',
      'int8-matmul',
      'int8-ops',
    ])
      expect(r.stdout).toMatch(new RegExp(`^  ${sub} `, 'm'));
  });

  it('an unknown subcommand is one line on stderr and exit 2', async () => {
    const r = await runCli('bench', 'nope');
    expect(r.status).toBe(2);
    expect(r.stdout).toBe('');
    expect(r.stderr.trim().split('\n')).toHaveLength(1);
    expect(r.stderr).toContain("unknown bench subcommand 'nope'");
  });

  it.each([
    [['localize', '--res', '300'], /--res 224 or 512/],
    [['memory', '--runtime', 'gpu'], /--runtime must be node or web/],
    [['memory', '--bogus'], /Unknown option '--bogus'.*see reloc3r bench memory --help/],
    [['visloc', '--runtime', 'gpu'], /--runtime must be node or web, got 'gpu'/],
    [['visloc', '--queries', '0'], /--queries must be a positive integer/],
    [['visloc', '--small', '--checkpoint', 'x.safetensors'], /--small or --checkpoint FILE, not both/],
    [['memory', '--dtype', 'int4'], /--dtype must be fp32, fp16 or q8/],
    [['q8-deviation'], /--model PATH is required/],
    [['q8-deviation', '--model', 'x', '--runtime', 'gpu'], /--runtime must be node or web/],
    [['int8-matmul', '--rounds', '0'], /--rounds must be a positive integer/],
    [['int8-matmul', '--runtime', 'gpu'], /--runtime must be web or node/],
    [['int8-ops', '--res', '300'], /--res takes 224 and\/or 512, got '300'/],
    [['int8-ops', '--runs', '0'], /--runs must be a positive integer/],
  ])('bench %j refuses bad options before any work, exit 2', async (args, message) => {
    const r = await runCli('bench', ...args);
    expect(r.status).toBe(2);
    expect(r.stderr).toMatch(message);
  });
});
