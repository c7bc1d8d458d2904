/** `reloc3r bench --help` (kept apart from run.ts so the CLI can print it without loading Vite and Playwright). */
export const BENCH_USAGE = `reloc3r bench [options]          (npm run bench -- [options])

Times the pipeline stages (preprocess, encoder, decoder + head, SVD + motion averaging, whole pair) of the
full-size Reloc3r architecture with random weights (official key layout; generated once into
$RELOC3R_BENCH_DIR, default <tmp>/reloc3r-bench), side by side: onnxruntime-node CPU, onnxruntime-web WASM in
Node, Chromium WASM (headless /usr/bin/chromium, the app's web/bench.html page, weights by URL). Also the fp16
checkpoint's load time and memory, and video frames/s with and without the keyframe token cache. Writes
results/bench-<date>.md and .json and prints the markdown. Takes 15-25 min on 2 cores with the defaults.

  --res 224,512          input sizes (224 = 224x224, 512 = 512x384)          default 224,512
  --backends LIST        node,wasm,chromium                                    default all three
  --runs N               timed runs per backend and size (median)             default 3
  --warmup N             untimed warm-up runs                                  default 1
  --threads N            onnxruntime-node / Node WASM threads                  default: logical cores
  --chromium-threads L   Chromium WASM thread counts, one row each            default: cores and the app's choice
  --no-fp16              skip the fp16-checkpoint load rows
  --no-video             skip the video frames/s rows
  --video-queries N      query frames per localize run                         default 3
  --video-rounds N       localize rounds (cached and naive each)               default 2
  --quick                --res 224 --runs 1 --no-fp16, video 2 frames x 1 round (a few minutes)
  --checkpoint FILE      use this full-size checkpoint instead of the random one
  --out DIR              where to write the results                            default results/
  --no-write             print only
  --update-readme        also replace the README's benchmark section with this run's tables
  --json                 print the JSON report instead of the markdown
  --render FILE.json     re-render a saved report's markdown (and README with --update-readme); runs nothing`;
