//! The position optimisation split into independent blocks.
//!
//! With structured neighbourhoods ([`super::SolveParams::couple_glyphs`] off, the default)
//! no Laplacian term joins two glyphs and the temporal term joins a point only to itself
//! on other frames, so the all-frames system is block diagonal: one block per glyph, over
//! all frames. Each block is solved on its own (same minimiser, to rounding), and a guard
//! round re-solves only the blocks it stiffened. Coupled glyphs make one block of
//! everything, which is the joint solve itself.

use kurbo::Point;

use crate::guard::rounds::CheckMemo;
use crate::laplacian::{LaplacianParams, LaplacianSolver, TemporalParams};
use crate::{Contour, CoreError, Outline, Stage};

/// The blocks of one deformation, with each block's per-frame stiffness.
pub(crate) struct Blocks {
    blocks: Vec<Block>,
    /// Per node: its block and its index within it.
    block_of: Vec<(u32, u32)>,
    frames: usize,
    /// Every frame at once (λ > 0), or frame by frame.
    joint: bool,
    temporal: TemporalParams,
    /// All parts, for a block that spans them all.
    all_parts: Vec<u32>,
    /// The guards' checks of the last deformations, when a [`SolverCache`] keeps them.
    memo: Option<CheckMemo>,
    /// Frees each block's per-frame factors once it is first solved (a large deformation
    /// for one deformation only, see [`Blocks::for_one_deformation`]).
    release_first: bool,
}

struct Block {
    /// The block's nodes (global indices, ascending).
    nodes: Vec<usize>,
    /// The glyph the block is, or `None` for one block of every node.
    part: Option<u32>,
    solver: LaplacianSolver,
    /// α's multiplier per frame and node (`frames × nodes.len()`).
    stiffness: Vec<f64>,
    /// Per frame: stiffened since the block was last solved there.
    dirty: Vec<bool>,
    /// Solved at least once (so `out` holds its last solution).
    solved: bool,
}

impl Blocks {
    /// Splits the nodes into blocks by `node_parts` (`None`: one block), with the
    /// neighbourhoods `neighbours` (global node indices, none across parts when split).
    /// Rest sizes are the whole shape's, so that the solve's floors do not change.
    #[allow(clippy::too_many_arguments, reason = "one block's inputs, named at the one call site")]
    pub(crate) fn new(
        node_rest: &[Point],
        node_parts: Option<&[u32]>,
        part_count: usize,
        neighbours: Vec<Vec<u32>>,
        params: LaplacianParams,
        frames: usize,
        joint: bool,
        temporal: TemporalParams,
    ) -> Result<Self, CoreError> {
        let m = node_rest.len();
        let scale = crate::laplacian::shape_scale(node_rest);
        // One block per part, unless a neighbourhood crosses parts.
        let split = node_parts.filter(|parts| {
            neighbours.iter().enumerate().all(|(j, nb)| nb.iter().all(|&k| parts[k as usize] == parts[j]))
        });
        let mut members: Vec<(Option<u32>, Vec<usize>)> = match split {
            Some(parts) => {
                let mut by_part: Vec<Vec<usize>> = vec![Vec::new(); part_count.max(1)];
                for (j, &p) in parts.iter().enumerate() {
                    if p as usize >= by_part.len() {
                        by_part.resize(p as usize + 1, Vec::new());
                    }
                    by_part[p as usize].push(j);
                }
                by_part
                    .into_iter()
                    .enumerate()
                    .filter(|(_, v)| !v.is_empty())
                    .map(|(p, v)| (Some(p as u32), v))
                    .collect()
            }
            None => vec![(None, (0..m).collect())],
        };
        let mut block_of = vec![(0u32, 0u32); m];
        for (b, (_, nodes)) in members.iter().enumerate() {
            for (i, &n) in nodes.iter().enumerate() {
                block_of[n] = (b as u32, i as u32);
            }
        }
        let mut neighbours = neighbours;
        let mut blocks: Vec<Block> = Vec::with_capacity(members.len());
        // Blocks by their neighbourhoods: a glyph that appears again has the same ones, and
        // its solver takes the first's pattern and symbolic factor.
        let mut seen: std::collections::HashMap<Vec<Vec<u32>>, usize> = std::collections::HashMap::new();
        for (part, nodes) in members.drain(..) {
            let rest: Vec<Point> = nodes.iter().map(|&n| node_rest[n]).collect();
            let nb: Vec<Vec<u32>> = nodes
                .iter()
                .map(|&n| std::mem::take(&mut neighbours[n]).into_iter().map(|k| block_of[k as usize].1).collect())
                .collect();
            let like = seen.get(&nb).map(|&b| &blocks[b].solver);
            let solver = LaplacianSolver::with_neighbors_like(&rest, nb.clone(), params, scale, like)?;
            seen.entry(nb).or_insert(blocks.len());
            let len = nodes.len();
            blocks.push(Block {
                nodes,
                part,
                solver,
                stiffness: vec![1.0; frames * len],
                dirty: vec![false; frames],
                solved: false,
            });
        }
        let all_parts = (0..part_count as u32).collect();
        Ok(Blocks { blocks, block_of, frames, joint, temporal, all_parts, memo: None, release_first: false })
    }

    /// Ready for a new deformation of the same outline and parameters: no stiffness,
    /// every block to be solved and reported. The solvers keep their rest data and their
    /// last per-frame factors and solution, so frames whose targets did not change are
    /// not factorised again and the joint solve starts from the last solution.
    fn reset(&mut self) {
        for b in &mut self.blocks {
            b.stiffness.fill(1.0);
            b.dirty.fill(false);
            b.solved = false;
        }
    }

    /// For one deformation only, not kept by a [`SolverCache`]: the solvers keep only
    /// what this deformation's guard rounds need ([`LaplacianSolver::set_single_use`]).
    /// Past [`RELEASE_NODE_FRAMES`], each block's per-frame factors go after its first
    /// solve: most blocks are never solved again, and a guard round factorises again only
    /// the frames its window reaches (to the same factors, so the result is the same).
    /// Held for every block until the first checks, they were 334 MB of issue #16's word
    /// cloud (941 MiB at its peak, 815 MiB without); on small texts, factorising again
    /// cost more than keeping them (15 % on "UIST" in Akronim).
    pub(crate) fn for_one_deformation(mut self) -> Self {
        for b in &mut self.blocks {
            b.solver.set_single_use(true);
        }
        self.release_first = self.node_frames() > release_node_frames();
        self
    }

    /// Nodes times frames: what the kept per-frame data grows with.
    fn node_frames(&self) -> usize {
        self.block_of.len() * self.frames
    }

    /// Multiplies α at `node` on frame `f` by `factor` for the next [`resolve`](Self::resolve).
    pub(crate) fn stiffen(&mut self, f: usize, node: usize, factor: f64) {
        let (b, i) = self.block_of[node];
        let block = &mut self.blocks[b as usize];
        block.stiffness[f * block.nodes.len() + i as usize] *= factor;
        block.dirty[f] = true;
    }

    /// Solves every block: `aligned[f]` are the targets of frame f's nodes, `out[f]`
    /// receives the solution. `progress` is told of each frame solved one by one; `stop`
    /// is asked between blocks (and frames).
    pub(crate) fn solve(
        &mut self,
        aligned: &[Vec<Point>],
        out: &mut [Vec<Point>],
        progress: &mut dyn FnMut(usize, usize),
        stop: &dyn Fn(Stage) -> Result<(), CoreError>,
    ) -> Result<(), CoreError> {
        for b in &mut self.blocks {
            b.dirty.fill(true);
        }
        self.solve_dirty(aligned, out, progress, stop, false)?;
        Ok(())
    }

    /// Solves again the blocks stiffened since they were last solved; returns per frame
    /// the parts whose solution may have changed there.
    pub(crate) fn resolve(
        &mut self,
        aligned: &[Vec<Point>],
        out: &mut [Vec<Point>],
        stop: &dyn Fn(Stage) -> Result<(), CoreError>,
    ) -> Result<Vec<Vec<u32>>, CoreError> {
        self.solve_dirty(aligned, out, &mut |_, _| {}, stop, true)
    }

    fn solve_dirty(
        &mut self,
        aligned: &[Vec<Point>],
        out: &mut [Vec<Point>],
        progress: &mut dyn FnMut(usize, usize),
        stop: &dyn Fn(Stage) -> Result<(), CoreError>,
        again: bool,
    ) -> Result<Vec<Vec<u32>>, CoreError> {
        let frames = self.frames;
        let mut changed: Vec<Vec<u32>> = vec![Vec::new(); frames];
        let gather = |nodes: &[usize], f: usize| -> Vec<Point> { nodes.iter().map(|&n| aligned[f][n]).collect() };
        if self.joint {
            let count = self.blocks.len();
            let (temporal, all_parts) = (&self.temporal, &self.all_parts[..]);
            // See [`Blocks::for_one_deformation`].
            let release = self.release_first && !again;
            // One block's joint solve (blocks are independent).
            let solve = |block: &mut Block| -> Result<Vec<Vec<Point>>, CoreError> {
                let targets: Vec<Vec<Point>> = (0..frames).map(|f| gather(&block.nodes, f)).collect();
                let stiff = block.stiffness.iter().any(|&s| s != 1.0).then_some(&block.stiffness[..]);
                let solved = block.solver.solve_sequence_stiffened(&targets, temporal, stiff);
                if release {
                    block.solver.release_factors_keeping_start();
                }
                solved
            };
            // Its solution into `out`, and the parts it changed into `changed`.
            let put = |block: &mut Block, solved: &[Vec<Point>], out: &mut [Vec<Point>], changed: &mut [Vec<u32>]| {
                let parts = block.part.as_ref().map_or(all_parts, std::slice::from_ref);
                // A re-solve moves only the frames near those stiffened (the joint solve
                // works on a window around them): the others keep their values exactly,
                // and need no new checks.
                for (f, s) in solved.iter().enumerate() {
                    let mut moved = false;
                    for (&n, &p) in block.nodes.iter().zip(s) {
                        moved |= out[f][n] != p;
                        out[f][n] = p;
                    }
                    if moved || !block.solved {
                        changed[f].extend_from_slice(parts);
                    }
                }
                block.dirty.fill(false);
                block.solved = true;
            };
            let dirty = self.blocks.iter_mut().enumerate().filter(|(_, b)| b.dirty.iter().any(|&d| d));
            let threads = solve_threads(count);
            if threads <= 1 {
                for (bi, block) in dirty {
                    stop(Stage::Block { block: bi + 1, of: count, again })?;
                    let solved = solve(block)?;
                    put(block, &solved, out, &mut changed);
                }
            } else {
                #[cfg(not(target_arch = "wasm32"))]
                on_threads(threads, dirty, &solve, &put, out, &mut changed, &|bi| {
                    stop(Stage::Block { block: bi + 1, of: count, again })
                })?;
                // The parts of each frame in block order, as one thread puts them.
                for parts in &mut changed {
                    parts.sort_unstable();
                }
            }
        } else {
            for f in 0..frames {
                let mut any = false;
                for block in &mut self.blocks {
                    if !block.dirty[f] {
                        continue;
                    }
                    if !any {
                        stop(Stage::Frame { frame: f + 1, again })?;
                        any = true;
                    }
                    let len = block.nodes.len();
                    let stiff = &block.stiffness[f * len..(f + 1) * len];
                    let targets = gather(&block.nodes, f);
                    let stiffened = stiff.iter().any(|&s| s != 1.0);
                    block.solver.set_stiffness(stiffened.then_some(stiff))?;
                    let solved = block.solver.solve_frame(&targets);
                    block.solver.set_stiffness(None)?;
                    for (&n, &p) in block.nodes.iter().zip(&solved?) {
                        out[f][n] = p;
                    }
                    block.dirty[f] = false;
                    changed[f].extend_from_slice(block.part.as_ref().map_or(&self.all_parts[..], std::slice::from_ref));
                }
                progress(f + 1, frames);
            }
        }
        Ok(changed)
    }
}

/// Nodes times frames past which a deformation's blocks free their factors after their
/// first solve ([`Blocks::for_one_deformation`]): the factors are about 80 bytes a node
/// and frame, so this keeps up to about 160 MB of them.
const RELEASE_NODE_FRAMES: usize = 2_000_000;

/// [`RELEASE_NODE_FRAMES`], or 0 where a test asks for the factors to go at any size.
fn release_node_frames() -> usize {
    #[cfg(test)]
    if RELEASE_ALWAYS.get() {
        return 0;
    }
    RELEASE_NODE_FRAMES
}

#[cfg(test)]
thread_local! {
    /// Set by a test on its own thread: deformations free their factors after the first
    /// solve whatever their size.
    pub(crate) static RELEASE_ALWAYS: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Threads that solve blocks at once: [`threads`], one with a single block.
fn solve_threads(blocks: usize) -> usize {
    if blocks < 2 {
        1
    } else {
        threads()
    }
}

/// Threads the deformation's parallel stages (the blocks' solves, the first checks) use:
/// up to [`THREADS`], as many as the machine has cores, one in WebAssembly (no threads
/// there).
pub(crate) fn threads() -> usize {
    if cfg!(target_arch = "wasm32") {
        return 1;
    }
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get).min(THREADS)
}

/// At most this many threads work at once (each solve holds one block's temporaries).
const THREADS: usize = 2;

/// One block's joint solve, on any thread.
#[cfg(not(target_arch = "wasm32"))]
type SolveBlock<'a> = dyn Fn(&mut Block) -> Result<Vec<Vec<Point>>, CoreError> + Sync + 'a;
/// Puts one block's solution into the frames and the parts it changed.
#[cfg(not(target_arch = "wasm32"))]
type PutBlock<'a> = dyn Fn(&mut Block, &[Vec<Point>], &mut [Vec<Point>], &mut [Vec<u32>]) + Sync + 'a;

/// Solves the blocks of `dirty` on `threads` threads, each taking the next block when it
/// is done with one, and puts each solution (`put`) in turn under a lock. Only this
/// thread asks `stop(block)`, before each block it takes (the stop check need not be
/// shared); the others give up when it or a solve fails. Returns the first error.
#[cfg(not(target_arch = "wasm32"))]
#[allow(clippy::too_many_arguments, reason = "solve_dirty's parts, named at the one call site")]
fn on_threads<'b, I>(
    threads: usize,
    dirty: I,
    solve: &SolveBlock<'_>,
    put: &PutBlock<'_>,
    out: &mut [Vec<Point>],
    changed: &mut [Vec<u32>],
    stop: &dyn Fn(usize) -> Result<(), CoreError>,
) -> Result<(), CoreError>
where
    I: Iterator<Item = (usize, &'b mut Block)> + Send,
{
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Mutex;
    let queue = Mutex::new(dirty);
    let sink = Mutex::new((out, changed));
    let failed = AtomicBool::new(false);
    let error: Mutex<Option<CoreError>> = Mutex::new(None);
    let fail = |e: CoreError| {
        failed.store(true, Ordering::Relaxed);
        let mut first = error.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        first.get_or_insert(e);
    };
    let work = |ask: Option<&dyn Fn(usize) -> Result<(), CoreError>>| {
        while !failed.load(Ordering::Relaxed) {
            let next = queue.lock().unwrap_or_else(std::sync::PoisonError::into_inner).next();
            let Some((bi, block)) = next else { break };
            if let Some(Err(e)) = ask.map(|ask| ask(bi)) {
                fail(e);
                break;
            }
            match solve(block) {
                Ok(solved) => {
                    let mut guard = sink.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                    let (out, changed) = &mut *guard;
                    put(block, &solved, out, changed);
                }
                Err(e) => {
                    fail(e);
                    break;
                }
            }
        }
    };
    std::thread::scope(|scope| {
        for _ in 1..threads {
            // A thread the system will not give is work this one does.
            if std::thread::Builder::new().spawn_scoped(scope, || work(None)).is_err() {
                break;
            }
        }
        work(Some(stop));
    });
    match error.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// The position optimisation of one deformation: its blocks, the nodes' targets on every
/// frame, and their last solution.
pub(crate) struct Solution {
    blocks: Blocks,
    /// Per frame, the nodes' targets (the aligned frame, after the target guards).
    targets: Vec<Vec<Point>>,
    /// Per frame, the nodes' solved positions.
    pub solved: Vec<Vec<Point>>,
}

impl Solution {
    /// Solves every block once.
    pub(crate) fn new(
        blocks: Blocks,
        targets: Vec<Vec<Point>>,
        progress: &mut dyn FnMut(usize, usize),
        stop: &dyn Fn(Stage) -> Result<(), CoreError>,
    ) -> Result<Self, CoreError> {
        let nodes = targets.first().map_or(0, Vec::len);
        let mut s = Solution { blocks, solved: vec![vec![Point::ZERO; nodes]; targets.len()], targets };
        s.blocks.solve(&s.targets, &mut s.solved, progress, stop)?;
        Ok(s)
    }

    /// Multiplies α at `node` on frame `f` by `factor` for the next [`resolve`](Self::resolve).
    pub(crate) fn stiffen(&mut self, f: usize, node: usize, factor: f64) {
        self.blocks.stiffen(f, node, factor);
    }

    /// Frees the kept factors of the blocks whose parts `settled` marks (parts no guard
    /// round will stiffen); the one block of coupled glyphs keeps them.
    pub(crate) fn release_settled(&mut self, settled: &[bool]) {
        for block in &mut self.blocks.blocks {
            if block.part.is_some_and(|p| settled.get(p as usize).copied().unwrap_or(false)) {
                block.solver.release_frame_factors();
            }
        }
    }

    /// Solves again the blocks stiffened since they were last solved; returns per frame
    /// the parts whose solution may have changed there.
    pub(crate) fn resolve(
        &mut self,
        stop: &dyn Fn(Stage) -> Result<(), CoreError>,
    ) -> Result<Vec<Vec<u32>>, CoreError> {
        self.blocks.resolve(&self.targets, &mut self.solved, stop)
    }

    /// The memo of checks the blocks came with from a [`SolverCache`] (`None`: new blocks).
    pub(crate) fn take_memo(&mut self) -> Option<CheckMemo> {
        self.blocks.memo.take()
    }

    /// Keeps `memo` with the blocks, for the next deformation that takes them.
    pub(crate) fn put_memo(&mut self, memo: Option<CheckMemo>) {
        self.blocks.memo = memo;
    }

    /// The nodes' targets per frame, taken out (the solution cannot be solved again).
    pub(crate) fn take_targets(&mut self) -> Vec<Vec<Point>> {
        std::mem::take(&mut self.targets)
    }

    /// The blocks, for a [`SolverCache`].
    pub(crate) fn into_blocks(self) -> Blocks {
        self.blocks
    }
}

/// What a deformation's blocks depend on: the outline's points and contours, and the
/// solve's parameters. Equal keys make equal blocks.
#[derive(PartialEq)]
pub(crate) struct BlocksKey {
    points: Vec<Point>,
    contours: Vec<Contour>,
    parts: usize,
    laplacian: LaplacianParams,
    couple_glyphs: bool,
    frames: usize,
    joint: bool,
    temporal: TemporalParams,
}

impl BlocksKey {
    pub(crate) fn new(
        outline: &Outline,
        laplacian: LaplacianParams,
        couple_glyphs: bool,
        frames: usize,
        joint: bool,
        temporal: TemporalParams,
    ) -> Self {
        BlocksKey {
            points: outline.points.clone(),
            contours: outline.contours.clone(),
            parts: outline.parts.len(),
            laplacian,
            couple_glyphs,
            frames,
            joint,
            temporal,
        }
    }
}

/// Per-glyph solvers kept from one deformation to the next (an app's previews after an
/// edit): each glyph's neighbourhoods, rest Laplacian, pattern and symbolic factor, its
/// per-frame factors (with and without the guard's last stiffness) and its last
/// solutions (the same two), and the guards' checks of each glyph on each frame. A
/// deformation of the same outline with the same solve parameters and frame count takes
/// them ([`crate::deform::deform_cached`]): it factorises again only the frames whose
/// targets changed (a dragged key point moves one frame's), its joint solve and the guard
/// round's start from the last solutions, so that only the frames near the changed ones
/// are corrected, and a glyph whose points on a frame are within a millionth of a line
/// height of a kept check's takes that check's points and findings (with the same guard
/// settings). Its result agrees with an uncached one to the solve's tolerance (not bit for
/// bit).
///
/// Bounded: at most `max_entries` deformations, and at most `max_node_frames` nodes
/// times frames in all (the kept data is about 235 bytes per node and frame, more on the
/// frames the guard stiffened); the oldest entry goes first, and a deformation larger
/// than the bound is not kept.
pub struct SolverCache {
    entries: Vec<(BlocksKey, Blocks)>,
    max_entries: usize,
    max_node_frames: usize,
    /// Deformations that took their solvers from the cache.
    hits: usize,
}

impl SolverCache {
    /// The bounds of [`SolverCache::default`]: 4 entries, 400,000 node-frames in all
    /// (about 80 MB; "Hello\nrobot" in Akronim on 8 frames is 19,000).
    pub const DEFAULT_ENTRIES: usize = 4;
    /// See [`SolverCache::DEFAULT_ENTRIES`].
    pub const DEFAULT_NODE_FRAMES: usize = 400_000;

    /// An empty cache with these bounds.
    pub const fn new(max_entries: usize, max_node_frames: usize) -> Self {
        SolverCache { entries: Vec::new(), max_entries, max_node_frames, hits: 0 }
    }

    /// Deformations kept.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether none is kept.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Deformations that took their solvers from this cache (and from those merged into it).
    pub fn hits(&self) -> usize {
        self.hits
    }

    /// Drops every entry.
    pub fn clear(&mut self) {
        self.entries.clear();
    }

    /// Moves every entry out into a new cache with the same bounds, leaving this one
    /// empty: a shared cache lends its entries to one deformation without being locked
    /// while it runs, and [`merge`](Self::merge)s them back after.
    pub fn take_all(&mut self) -> SolverCache {
        SolverCache { entries: std::mem::take(&mut self.entries), hits: 0, ..*self }
    }

    /// Moves `other`'s entries into this cache (newest last), within this cache's bounds,
    /// and adds its hits to this one's.
    pub fn merge(&mut self, other: SolverCache) {
        self.hits += other.hits;
        for (key, blocks) in other.entries {
            self.put(key, blocks);
        }
    }

    /// The blocks kept for `key`, taken out of the cache and reset for a new deformation.
    pub(crate) fn take(&mut self, key: &BlocksKey) -> Option<Blocks> {
        let at = self.entries.iter().position(|(k, _)| k == key)?;
        let (_, mut blocks) = self.entries.remove(at);
        blocks.reset();
        self.hits += 1;
        Some(blocks)
    }

    /// Keeps `blocks` under `key` (replacing an equal key's), dropping the oldest entries
    /// beyond the bounds.
    pub(crate) fn put(&mut self, key: BlocksKey, blocks: Blocks) {
        self.entries.retain(|(k, _)| *k != key);
        if blocks.node_frames() > self.max_node_frames || self.max_entries == 0 {
            return;
        }
        self.entries.push((key, blocks));
        let total = |e: &[(BlocksKey, Blocks)]| e.iter().map(|(_, b)| b.node_frames()).sum::<usize>();
        while self.entries.len() > self.max_entries || total(&self.entries) > self.max_node_frames {
            self.entries.remove(0);
        }
    }
}

impl Default for SolverCache {
    fn default() -> Self {
        SolverCache::new(Self::DEFAULT_ENTRIES, Self::DEFAULT_NODE_FRAMES)
    }
}

impl std::fmt::Debug for SolverCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SolverCache")
            .field("entries", &self.entries.len())
            .field("max_entries", &self.max_entries)
            .field("max_node_frames", &self.max_node_frames)
            .field("hits", &self.hits)
            .finish()
    }
}
