/**
 * The viewer's public surface (the only place that imports three.js is src/viewer/). The app mounts one of the
 * scenes on a canvas it owns and feeds it plain pose data (OpenCV camera-to-world, row-major Mat4Rows) and images.
 */
export { PairScene, PAIR_COLORS, type PairInput, type PairSceneOptions } from './pair-scene.ts';
export {
  TrajectoryScene,
  TRAJECTORY_COLORS,
  type TrajectoryFrame,
  type TrajectorySceneOptions,
} from './trajectory-scene.ts';
export { MapScene, MAP_COLORS, type MapQuery, type MapSceneOptions } from './map-scene.ts';
export { type FrustumImage, HIGHLIGHT_COLOR } from './camera-frustum.ts';
export { MOTION_OVERLAY_COLORS, type MotionOverlayData, type MotionOverlayRay } from './motion-overlay.ts';
export type { ViewerInfo, ViewerOptions } from './orbit-viewer.ts';
export { threeMatrixFromCamToWorld } from './opencv-to-three.ts';
export {
  ExplainScene,
  EXPLAIN_COLORS,
  type AxesConvention,
  type ExplainCameras,
  type ExplainProbe,
} from './explain-scene.ts';
