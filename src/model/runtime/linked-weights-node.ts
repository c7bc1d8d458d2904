/**
 * onnxruntime-node sessions loaded by path. Each graph is written into a fresh temp folder beside a hard link to the
 * weights file, named as the graph's external-data `location`; ORT then resolves the external data itself and maps
 * the file instead of copying it into its heap (full-size fp32: 1.8 GB peak vs 2.5-3.2 GB read by byte ranges). A
 * hard link needs the same filesystem, so the folder goes where the weights' filesystem is. No symlink: ORT (1.31)
 * resolves links and refuses external data outside the graph's folder. The folder is removed as soon as the
 * session exists (the mapping outlives the link), and also when creation fails. A killed process cannot do that,
 * so the folder's name carries its pid and the next process to use a parent folder removes those of dead pids.
 */
import * as fsp from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { basename, dirname, join } from 'node:path';
import type { ExternalDataEntry, OrtRuntime, PathLoadingRuntime, SessionConfig } from './types.ts';

/** The filesystem call that places the weights beside the graph (injectable: tests make it fail). */
export interface LinkFs {
  link(existingPath: string, newPath: string): Promise<void>;
}

/** No hard link (or no temp folder for it) could be made: the caller falls back to handing over the bytes. */
export class LinkUnavailableError extends Error {
  override name = 'LinkUnavailableError';
}

export interface LinkedWeightsOptions {
  fs?: LinkFs;
  /** Where the temp folders go. Default: the system temp folder if it is on the weights' filesystem, else the weights' own folder (then the system temp folder if that is read-only). */
  tmpParent?: string;
}

async function sameDevice(a: string, b: string): Promise<boolean> {
  try {
    return (await fsp.stat(a)).dev === (await fsp.stat(b)).dev;
  } catch {
    return false;
  }
}

const FOLDER_PREFIX = 'reloc3r-graph-';
/** `[.]reloc3r-graph-<pid>-<mkdtemp suffix>` */
const FOLDER_NAME = /^\.?reloc3r-graph-(\d+)-[^/]+$/;

function isAlive(pid: number): boolean {
  try {
    process.kill(pid, 0);
    return true;
  } catch (e) {
    // EPERM: the process exists but belongs to someone else.
    return (e as NodeJS.ErrnoException).code === 'EPERM';
  }
}

const swept = new Set<string>();

/** Removes the graph folders in `parent` left by processes that no longer exist (once per parent and process). */
async function removeStaleGraphFolders(parent: string): Promise<void> {
  if (swept.has(parent)) return;
  swept.add(parent);
  let names: string[];
  try {
    names = await fsp.readdir(parent);
  } catch {
    return;
  }
  const stale = names.filter((name) => {
    const pid = Number(FOLDER_NAME.exec(name)?.[1]);
    return Number.isSafeInteger(pid) && pid > 0 && pid !== process.pid && !isAlive(pid);
  });
  for (const name of stale) {
    try {
      await fsp.rm(join(parent, name), { recursive: true, force: true });
    } catch {
      // Another user's folder that we may not remove: left to them.
    }
  }
}

async function mkdtempSwept(parent: string, prefix: string): Promise<string> {
  await removeStaleGraphFolders(parent);
  return fsp.mkdtemp(join(parent, `${prefix}${process.pid}-`));
}

async function makeTempDir(weightsPath: string, tmpParent: string | undefined): Promise<string> {
  const parent = tmpParent ?? tmpdir();
  if (!tmpParent && !(await sameDevice(parent, weightsPath))) {
    try {
      return await mkdtempSwept(dirname(weightsPath), `.${FOLDER_PREFIX}`);
    } catch {
      // A read-only folder: the system temp folder, where the link fails and the caller reads byte ranges.
    }
  }
  try {
    return await mkdtempSwept(parent, FOLDER_PREFIX);
  } catch (e) {
    throw new LinkUnavailableError(`cannot make a temp folder for the graph: ${(e as Error).message}`);
  }
}

async function placeBeside(fs: LinkFs, weightsPath: string, linkPath: string): Promise<void> {
  try {
    await fs.link(weightsPath, linkPath);
  } catch (e) {
    throw new LinkUnavailableError(`cannot hard-link ${weightsPath} beside the graph: ${(e as Error).message}`);
  }
}

/**
 * `base` with createSession taking external data given as local file paths (`data` a string): written to a temp
 * folder, linked, loaded by path, cleaned up. Byte entries are not accepted: use `base` for those.
 */
export function linkedWeightsRuntime(base: PathLoadingRuntime, options: LinkedWeightsOptions = {}): OrtRuntime {
  const fs = options.fs ?? fsp;
  return {
    name: base.name,
    backends: base.backends,
    acceptsUrlData: true,
    float32: (data, dims) => base.float32(data, dims),
    async createSession(model: Uint8Array, externalData: readonly ExternalDataEntry[], config: SessionConfig) {
      const files = externalData.map(({ path, data }) => {
        if (typeof data !== 'string') throw new Error('linked weights need each external data file as a path');
        if (path !== basename(path) || path === '..' || path === '.')
          throw new Error(`external data location '${path}' must be a plain file name`);
        return { location: path, file: data };
      });
      const dir = await makeTempDir(files[0]?.file ?? tmpdir(), options.tmpParent);
      try {
        for (const { location, file } of files) await placeBeside(fs, file, join(dir, location));
        const graphPath = join(dir, 'graph.onnx');
        await fsp.writeFile(graphPath, model);
        return await base.createSessionFromPath(graphPath, config);
      } finally {
        await fsp.rm(dir, { recursive: true, force: true });
      }
    },
  };
}
