#!/usr/bin/env node
// The CLI is written in TypeScript (scripts/cli.ts); tsx compiles it on the fly, so no build step is needed.
import { tsImport } from 'tsx/esm/api';

const { main } = await tsImport('../scripts/cli.ts', import.meta.url);
process.exitCode = await main(process.argv.slice(2));
