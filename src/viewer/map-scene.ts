/**
 * The map view of visual localization against a posed database: every database camera as a frustum (grey-blue,
 * no image), each localized query as a frustum (green; red when its centre was flagged degenerate) with a line to
 * each database camera it was localized against. World = the database's. One query can be selected (yellow,
 * larger; clicking or tapping its frustum selects it and calls onSelect, frustum-picker.ts), and one query's
 * motion-averaging rays drawn (MotionOverlay). Until the user moves the view, every change re-frames the whole
 * map. Renders on demand only.
 *
 * API
 *   new MapScene(canvas, options?)
 *   .setDatabase(cameras: Mat4Rows[]): void        replace the database frusta (clears the queries)
 *   .addQuery(query: MapQuery): void               add, or replace the query with the same index
 *   .clearQueries(): void                          (also clears the selection and the overlay)
 *   .selectQuery(index | null) / .selectedIndex    highlight one query (kept if that query arrives later)
 *   .onSelect: ((index) => void) | null            called when a click or tap hits a query's frustum
 *   .queryAt(clientX, clientY): number | null      the query under a viewport point
 *   .screenPositionOf(index): { x, y } | null      CSS px of a query's image-plane centre (for tests, labels)
 *   .setMotionOverlay(data | null) / .motionOverlay   draw (or remove) one query's rays, centre and candidates
 *   .databaseCount / .queryCount: number
 *   .setFrustumScale(s) / resetView() / requestRender() / renderNow() / resize() / info() / dispose()
 */
import { BufferGeometry, LineBasicMaterial, LineSegments, type Vector3 } from 'three';
import type { Mat4Rows } from '../geometry/mat4.ts';
import type { CameraFrustum, FrustumImage } from './camera-frustum.ts';
import { checkFrustumScale } from './core-scene.ts';
import { SelectableScene, type SelectableSceneOptions } from './selectable-scene.ts';

export interface MapQuery {
  index: number;
  camToWorld: Mat4Rows;
  /** Indices of the database cameras used. */
  database: number[];
  degenerate?: boolean;
  image?: FrustumImage | null;
  aspect?: number;
}

export const MAP_COLORS = { database: 0x8a94a8, query: 0x34c759, degenerate: 0xff3b30, link: 0xffd60a } as const;

interface Placed {
  frustum: CameraFrustum;
  centre: Vector3;
}

export type MapSceneOptions = SelectableSceneOptions;

export class MapScene extends SelectableScene {
  private database: Placed[] = [];
  private readonly queries = new Map<number, Placed & { links: LineSegments<BufferGeometry, LineBasicMaterial> }>();

  constructor(canvas: HTMLCanvasElement, options: MapSceneOptions = {}) {
    super('MapScene', canvas, options);
  }

  get databaseCount(): number {
    return this.database.length;
  }

  get queryCount(): number {
    return this.queries.size;
  }

  private place(camToWorld: Mat4Rows, color: number, image?: FrustumImage | null, aspect?: number): Placed {
    return this.placeFrustum({ image, aspect, scale: this.frustumScale, color, showAxes: false }, camToWorld);
  }

  setDatabase(cameras: readonly Mat4Rows[]): void {
    this.assertLive();
    this.clearQueries();
    for (const d of this.database) d.frustum.dispose();
    this.database = cameras.map((c) => this.place(c, MAP_COLORS.database));
    this.autoFrame = true;
    this.contentChanged();
  }

  addQuery(q: MapQuery): void {
    this.assertLive();
    for (const d of q.database) {
      if (!this.database[d]) throw new Error(`query ${q.index} uses database camera ${d}, which is not in the map`);
    }
    this.removeQuery(q.index);
    const placed = this.place(q.camToWorld, q.degenerate ? MAP_COLORS.degenerate : MAP_COLORS.query, q.image, q.aspect);
    const points = q.database.flatMap((d) => [placed.centre, this.database[d].centre]);
    if (this.selectedIndex === q.index) placed.frustum.setHighlighted(true);
    this.picker.add(placed.frustum.pickTarget, q.index);
    const links = new LineSegments(
      new BufferGeometry().setFromPoints(points),
      new LineBasicMaterial({ color: MAP_COLORS.link, transparent: true, opacity: 0.7 }),
    );
    this.core.content.add(links);
    this.queries.set(q.index, { ...placed, links });
    this.contentChanged();
  }

  clearQueries(): void {
    this.assertLive();
    for (const i of [...this.queries.keys()]) this.removeQuery(i);
    this.select(null);
    this.setMotionOverlay(null);
  }

  selectQuery(index: number | null): void {
    this.select(index);
  }

  queryAt(clientX: number, clientY: number): number | null {
    return this.pickAt(clientX, clientY);
  }

  setFrustumScale(scale: number): void {
    this.assertLive();
    checkFrustumScale(scale);
    this.frustumScale = scale;
    for (const p of [...this.database, ...this.queries.values()]) p.frustum.setScale(scale);
    this.core.requestRender();
  }

  protected frustumOf(index: number): CameraFrustum | undefined {
    return this.queries.get(index)?.frustum;
  }

  protected disposeItems(): void {
    for (const i of [...this.queries.keys()]) this.removeQuery(i);
    for (const d of this.database) d.frustum.dispose();
    this.database = [];
  }

  private removeQuery(index: number): void {
    const q = this.queries.get(index);
    if (!q) return;
    this.picker.remove(q.frustum.pickTarget);
    q.frustum.dispose();
    q.links.removeFromParent();
    q.links.geometry.dispose();
    q.links.material.dispose();
    this.queries.delete(index);
  }
}
