//! Exact persistent homology, coefficients mod 2, dimensions 0 and 1, of the flag complex
//! of a weighted graph in the superlevel filtration, and the topological loss of DESIGN §6
//! with its gradient.
//!
//! Vertices are present from p = 1, edge e enters at p = w_e ∈ [0, 1], a triangle at the
//! smallest weight of its edges. Bars have birth ≥ death; essential bars (one H0 bar per
//! component, H1 classes of the whole complex such as the two cycles of a periodic box)
//! die at 0. Each bar names the simplices that create and destroy it and the **edges whose
//! weights are its birth and death**, so a learning crate can gather its own tensors at
//! those edges (this crate has no machine-learning dependency).
//!
//! * [`persistence()`] / [`persistence_batch`] / [`Workspace`] — the diagram.
//! * [`topo_loss`] / [`topo_loss_batch`] — L_topo = L_0 + L_1 from raw weights, with
//!   dL/dw̃ (normalised) and dL/dw (raw) per edge and the per-bar terms.
//! * [`bottleneck`] / [`wasserstein`] / [`optimal_matching`] — distances between diagrams.
//! * [`match_loss`] / [`match_gradient`] — the "match" loss: W2² to a true diagram, with
//!   dL/dw per edge.
//! * [`summarise`] — Betti curves, dominant H0 lifetime, H1 lifetimes, counts above ε.
//! * [`io`] — edge lists (CSV/Parquet) in, the shared `persistence` table out.
//! * [`stage`] — the pipeline stage (`pairs`, `edges` → `persistence`).
//! * [`generate`] — seeded random geometric graphs and triangular tori for tests/benches.
//!
//! # Design note: shortcuts used and left out
//!
//! Used (the route of Ripser, U. Bauer, J. Appl. Comput. Topol. 5, 2021, specialised to
//! dimension ≤ 2 of a flag complex given as a graph):
//!
//! * **Radix sort of the edges** (stable, on the weight in 32-bit fixed point, moving
//!   8-byte items of that key and the edge id: four 8-bit digits below 65,536 edges, two
//!   12-bit digits on the top 24 bits below 524,288, three 11-bit digits above; digits on
//!   which all keys agree skipped), then a sort of each run of keys equal on the sorted
//!   bits by the whole weight and id, so equal weights stay in edge-id order. At N =
//!   100,000 that leaves 324 runs (648 edges) with smooth weights and 215 with uniform;
//!   the float's high 32 bits, the coarse key before, hold only 20 bits of mantissa and
//!   left some 200,000 runs of 430,000 edges (load 241 → 228 ms, smooth, minima of six
//!   runs of each alternated in one process). Two 12-bit passes instead of three 11-bit
//!   ones made the load at N = 20,000 faster (11.02 → 10.73 ms smooth, 11.07 → 10.92
//!   uniform, builds alternated four times), and the digit widths as constants, the items
//!   made and counted in one pass and a scan for runs that tests neighbour pairs took the
//!   load at N = 1,000 from 0.349 to 0.314 ms (20,000 and 100,000 alike). The edges are
//!   then gathered into rank order from 16-byte records (ends and weight) packed while
//!   the input is checked, one cache line per edge instead of one per input column, each
//!   fetched 16 edges ahead (load step at N = 100,000 smooth 161 → 139 ms, minima in one
//!   process; the prefetch alone, from the three columns, 211–248 → 149–195 before), into
//!   local vectors rather than the workspace's fields, through which every push reloaded
//!   its vector (N = 20,000 load 10.71 → 10.45 ms smooth, 10.73 → 10.37 uniform; N =
//!   100,000 −2 %). Below 262,144 edges each edge is instead written to its rank as it is
//!   checked, the sort's inverse being in cache (N = 1,000 load 0.364 → 0.349 ms; at N =
//!   100,000 that was slower, 85.4 → 109.9). The adjacency rows come out sorted by
//!   neighbour from two scatters, no sort: the arcs by source, then each row's arcs
//!   reversed into their targets' rows in order of source, which also gives each row's
//!   first arc to a larger label and shows a duplicate as an arc written right after one
//!   from the same source (N = 20,000 load 11.12 → 10.70 ms smooth against a pass over
//!   the rows for them, N = 100,000 92.6 → 88.4). The second scatter's two buffers are
//!   zero-filled first although it writes every entry, which made it faster (N = 20,000
//!   load 10.43 → 10.01 ms smooth, 10.32 → 10.10 uniform; 1,000 and 100,000 alike),
//!   presumably as the fill brings their lines into cache without reading them.
//! * **Vertex labels in depth-first order of the maximum spanning forest** for graphs of
//!   at least 4,096 nodes: consecutive labels are joined by a forest edge, so the
//!   adjacency rows merged together lie close in memory (the benchmark graphs number
//!   their nodes in random spatial order). H0 runs first, on input ids, and its forest
//!   gives the order at the cost of a scatter of its n − 1 edges (H0 lists them as it
//!   finds them: a scan of every edge's forest mark for them cost 0.27 ms at N = 20,000);
//!   the breadth-first order of the whole graph used before needed a scatter of every arc
//!   in input ids and a copy of the rows in label order (load at N = 100,000 smooth 224 →
//!   175 and 222 → 178 ms, uniform 249 → 193 and 222 → 175, with a third, noisier run 232
//!   → 259 whose passes went 206 → 245 as well; N = 20,000 smooth 29.9 → 24.7, uniform
//!   30.3 → 26.7 and 30.3 → 24.7; minima, both orders alternated in one process; the
//!   passes and the reduction moved by −8 % to +9 % between the other runs, uniform
//!   weights taking the worse end). Pairings depend only on edge ranks, and every bar
//!   names input ids, so the diagram is unchanged (a unit test runs both orders).
//! * **Bit rows for small graphs** (at most 256 nodes, the training loop's size): the
//!   adjacency also as bit rows (at most four words each, which the rank-order pass below
//!   takes as fixed-size arrays) and an n × n table of each arc's rank,
//!   so common neighbours come from a word-wise AND instead of a merge of two rows.
//! * **Union-find for H0** on the maximum spanning forest (Kruskal in weight order). The
//!   forest edges are *cleared*: their dimension-1 columns are known to be zero. Kruskal
//!   stops at the edge that completes a spanning tree (n − 1 forest edges), as no later
//!   edge can join two components: H0 at N = 1,000 0.058 → 0.029 ms smooth, 0.052 → 0.025
//!   uniform; N = 20,000 1.49 → 0.77 and 1.33 → 0.71; N = 100,000 8.4 → 4.7 and 8.4 → 4.4
//!   (builds alternated).
//! * **Apparent pairs by a walk** (graphs not given the rank-order pass below): an edge
//!   with a lower triangle (one whose latest edge it is) pairs at zero length with the
//!   earliest of them, which is both its first cofacet and a triangle whose latest facet
//!   it is; these pairs are the vast majority of all H1 pairs and need no column at all.
//!   For edge {p, q} of rank r the partner's apex is the common neighbour, both of whose
//!   arcs come before r, with the smallest max(rank px, rank qx). q's arcs are marked
//!   with their ranks (once for all of q's edges to smaller labels, and cleared after),
//!   and p's row is walked in rank order until its ranks reach r or the best maximum so
//!   far: 6.0 steps on average at N = 20,000 with smooth weights and 5.5 with uniform (a
//!   temporary counter). The first 8 steps are taken without a branch, a step past the
//!   walk's end masked out, so that only the longer walks end in a mispredicted exit (N =
//!   20,000 pass 9.26 → 8.96 ms smooth, 9.13 → 8.54 uniform, builds alternated four
//!   times). With AVX2 (below) every step is in such a block of eight, taken at once: the
//!   arcs' ranks split into one vector, the marks of their eight neighbours loaded into
//!   another, the smallest maximum found across the lanes, block after block until one
//!   ends at or past the point where the scalar walk stops (an arc beyond it has a
//!   maximum no smaller than the best so far, so the partner is the same; a unit test
//!   compares both walks' partners on four graphs). Against the scalar walk, with the
//!   marks gathered (`vpgatherdd`): the pass at N = 20,000 9.19 → 7.71 ms smooth, 8.81 →
//!   7.46 uniform (builds alternated three times), N = 1,000 smooth 0.425 → 0.379, N =
//!   100,000 66.6 → 56.3 smooth and 63.5 → 54.4 uniform (twice, in a noisy period). The
//!   gather, microcoded on this Zen 2, held a quarter of the walk's samples in a profile;
//!   loading the eight marks one by one took the pass at N = 20,000 smooth 7.72 → 6.98 ms
//!   (five times; uniform 7.43 → 7.47), N = 100,000 52.3 → 44.5 and 48.4 → 46.4 (twice),
//!   N = 1,000 smooth 0.413 → 0.380. The scalar walk is kept as it was: the same loop in
//!   a function shared with the AVX2 one ran slower (N = 20,000 smooth pass 8.85 → 9.47
//!   ms, four times). The walk replaced a pass, tuned over several stops, that listed
//!   every triangle once (u < v < x: the upper neighbours of u marked, the candidates
//!   compacted to the triangles without a branch, each triangle proposing itself to its
//!   latest edge, which kept the earliest): the walk, before its branch-free steps, took
//!   the pass 12.85 → 8.80 ms smooth, 12.89 → 8.74 uniform at N = 20,000 (builds
//!   alternated six times), 73.2 → 47.4 and 73.3 → 47.5 at N = 100,000 (three times). A
//!   walk over both ends' rows until their first common neighbour had been tried before
//!   and was slower than that pass (below): marking one row for all its edges and walking
//!   the other only as far as the best maximum takes fewer steps. The partners go to a
//!   4-byte array by rank, from which the 32-byte pivot slots are built in order (written
//!   straight into the slots, the proposals of the triangle pass were a random write into
//!   45 MB at N = 100,000: pass, in one process, 141.8 → 123.4 ms smooth, 160.4 → 142.9
//!   uniform; N = 20,000 smooth 25.2 → 23.6).
//! * **Positive triangles left out of the columns** (graphs of at most 512 nodes, and
//!   those of at most 4,096 whose columns look many: at least 8 % of the edges outside
//!   the forest among every (m / 256)-th in rank order have no lower triangle, as with
//!   uniform weights on the benchmark graphs; smooth weights there give 1–5 %). A
//!   triangle that is the latest facet of a tetrahedron whose other three facets came
//!   earlier has a boundary that already bounds: it kills no H1 class, so it is never a
//!   pivot, and since a reduction only ever looks at a column's smallest key, its row can
//!   be dropped from every column without changing any pairing (the reduction does the
//!   same additions). A pass over the edges in rank order replaces the triangle pass: the
//!   *lower triangles* of edge h (those whose latest edge it is) are the common
//!   neighbours of its ends among the edges before h (bit rows AND-ed for at most 256
//!   nodes, rank-ordered row prefixes marked and scanned above that); the first of them
//!   in filtration order is h's apparent partner, and a later one is positive when its
//!   apex is joined, by an edge before h, to the apex of an earlier one (a bit row per
//!   node holds the edges before h). On the benchmark graphs this removes 69–80 % of the
//!   keys merged (N = 1,000 uniform: 545,361 → 155,003, with the same 13,068 additions).
//!   Bit-row graphs use a stronger form of the test: joined apices make two lower
//!   triangles' boundaries differ by earlier ones, and so does any path of earlier edges
//!   between apices, so only the earliest lower triangle of each connected component of
//!   the apices (flooded by OR-ing bit rows) is kept. That also saves the sort of all
//!   lower triangles: only the kept ones, one per component, are sorted. N = 120 uniform
//!   merges 10,674 keys instead of 14,365 (smooth 1,765 instead of 1,794; the same
//!   additions), and the two builds alternated three times (minima of 300 runs each) gave
//!   totals smooth 0.268, 0.271, 0.278 → 0.234, 0.246, 0.241 ms, uniform 0.501, 0.503,
//!   0.511 → 0.417, 0.425, 0.427 (the pass 0.158–0.165 → 0.128–0.137 smooth, 0.184–0.188
//!   → 0.147–0.150 uniform; the reduction 0.249–0.255 → 0.204–0.210 uniform). The
//!   rank-order pass of larger graphs keeps the one-tetrahedron test (below, under tried
//!   and left out), but sorts only the triangles it keeps: an apex joined to the
//!   partner's (the earliest) is dropped on one bit of that apex's row, and only the
//!   others are tested against every earlier apex (N = 1,000 smooth pass 2.58–2.77 →
//!   1.99–2.01 ms, uniform 3.21–3.63 → 2.94–3.52, the builds alternated three times,
//!   minima of 200 runs; the same keys). The prefixes of the two rows before h have their
//!   lengths kept per vertex, so both loops run over slices instead of searching for the
//!   arc of h (pass, in one process, smooth 2.19 → 1.81 and 2.12 → 1.73 ms, uniform 3.01
//!   → 2.64 and 3.56 → 3.10), and the pass indexes slices rather than the vectors, whose
//!   buffer address every write made it reload (builds alternated three times: smooth
//!   1.68–1.73 → 1.56–1.63 ms, uniform 2.56–2.80 → 2.40–2.50). The scan of the second
//!   prefix also tracks the earliest lower triangle, the partner, which a loop of its own
//!   looked for (its exit mispredicted once an edge: builds alternated, smooth 1.50 →
//!   1.38 ms, uniform 2.22 → 2.18).
//! * **Coboundaries written out by that pass** (the same graphs): each triangle that is
//!   not positive is appended, at its latest edge's step, to the lists of its three
//!   edges outside the forest (the only columns a reduction builds or adds). The steps
//!   come in rank order, h's own triangles in filtration order, and an earlier edge gets
//!   at most one key per step (the apex is fixed by that edge and h), so every list comes
//!   out sorted; a list has room for fewer keys than either end has neighbours (exactly
//!   the common neighbours, a popcount, on bit-row graphs). The reduction then reads its
//!   columns and the apparent edges' coboundaries instead of enumerating and sorting
//!   them: at N = 120 its time fell to a third (smooth, 0.108 → 0.036 ms) and to 59 %
//!   (uniform, 0.413 → 0.244), at N = 1,000 uniform 6.5 → 3.5 ms.
//! * **Those graphs' reduction over triangle ids**: the pass numbers the triangles it
//!   keeps as it writes them, which is filtration order (the steps come in rank order,
//!   each step's triangles sorted), and the lists hold these 4-byte ids. The working
//!   column is then a bit set over the ids (2.3 KiB at N = 1,000 uniform, whose pass
//!   keeps 18,660 triangles), an addition flips one bit per key of the added column
//!   instead of merging two sorted lists, and the pivot, the lowest bit set, is found by
//!   a scan that only moves forward, as every key added lies at or after the pivot it
//!   cancels. A second level, one bit per word that a flip has touched (cleared when the
//!   scan finds the word zero), lets the scan and the read-off of a reduced column skip
//!   the untouched words: without it, scanning every word up to the last one touched, the
//!   reduction at N = 1,000 uniform took 1.81 ms, with it 1.20 (builds alternated three
//!   times); gathering the second level's bits in a register while the sorted ids stay in
//!   one of its words, a branch, took 1.42, and flags per 8-word block, stored without a
//!   read, 1.95. Pivots are owned through an array by id, not the slots and hash map of
//!   the merging reduction below, which the other graphs keep; the columns, their order
//!   and their additions are the same (the unit test that forces every path compares
//!   them). The reduction against the merging one, builds alternated four times: N = 120
//!   uniform 0.144 → 0.083 ms, smooth 0.024 → 0.019; N = 1,000 uniform 1.788 → 1.202.
//!   Writing the ids first cost the pass 0.05 ms at N = 1,000 uniform (2.173 → 2.226);
//!   reserved up front and filled by plain pushes they cost nothing measurable (2.173 →
//!   2.143 ms, three rounds; N = 120 uniform 0.115 → 0.116).
//! * **Cohomology with emergent pairs and clearing** for the remaining columns (of the
//!   graphs given the walk, which have no triangle ids; the figures below at N = 120 and
//!   N = 1,000 uniform were taken before those graphs' reduction moved to ids), latest
//!   edge first: a column whose first cofacet is unclaimed is paired at once; otherwise
//!   it is reduced. An addition is one merge mod 2 of sorted vectors (galloping through
//!   the longer column when it is at least 8 times the other, else branch-free from both
//!   ends at once: two independent chains of compares, each of which would otherwise wait
//!   for the one before; reduction at N = 120 uniform 0.244 → 0.229 ms, N = 1,000 uniform
//!   3.70 → 3.51, N = 20,000 uniform 302 → 297, minima of runs alternated in one process;
//!   that loop indexes without bounds checks, whose six compares a step and the lengths
//!   they read back from the stack were much of it, N = 20,000 reduction uniform 142.1 →
//!   137.3 ms and smooth 21.0 → 20.5, N = 100,000 uniform 866 → 840, and it writes into
//!   the output's spare capacity, not zero-filled first, N = 20,000 uniform 136.8 →
//!   132.9, N = 1,000 uniform 1.899 → 1.786, builds alternated). The working column is
//!   two sorted lists whose sum mod 2 it is: an added column is merged into the short
//!   list of recent additions only, and that list into the bulk once it is more than a
//!   quarter of it, so most additions no longer pass over the whole column (reduction,
//!   with and without, alternated in one process: N = 20,000 uniform 255 → 217 and 255 →
//!   225 ms, smooth 39.2 → 37.9; N = 100,000 uniform 1,577 → 1,416, smooth 220 → 207; N =
//!   1,000 uniform 2.72 → 2.56; N = 120 alike; the two builds alternated three times,
//!   minima: N = 1,000 uniform 2.70–2.85 → 2.44–2.48, N = 120 uniform 0.200–0.212 →
//!   0.192–0.196); past 4,096 keys (the essential and longest-lived classes) the column
//!   moves to a radix heap (the keys pushed never fall below the last pivot, so a
//!   monotone queue suffices and cancellation is the parity of its lowest bucket). With
//!   galloping merges that switch point beats 256, the one before, wherever columns grow
//!   long (reduction at N = 1,000 uniform 3.42 → 2.47 ms, N = 20,000 uniform 298 → 238, N
//!   = 100,000 uniform 1,750 → 1,379, smooth 238 → 226; the builds alternated, more
//!   numbers in the constant's docs). On the benchmark graphs the heap now takes 15
//!   columns at N = 20,000 uniform and 81 at N = 100,000 uniform, none elsewhere (a
//!   temporary counter; the switch counts the keys of both lists, twice a pair not yet
//!   cancelled, and with one sorted vector it was 11 and 57). In graphs given the walk
//!   the coboundary of an apparent edge is enumerated from the adjacency rows (a
//!   branch-free merge: a key is written at every step and kept where the rows meet; with
//!   AVX2 an intersection of eight with eight, below) the first time it is added and then
//!   cached, sorted (at N = 100,000 with uniform weights 685,000 apparent additions touch
//!   421,000 edges). The reduced columns of the other pivots (1.4 to 9.7 % of the edges
//!   of the benchmark graphs at N = 20,000 and 100,000: 3,918 of 279,899 at N = 20,000
//!   smooth, 27,129 uniform) are stored sorted, instead of Ripser's reduction-matrix
//!   columns, so adding one is a copy. A pivot lookup reads one 32-byte slot per latest
//!   edge (its apparent partner, its first stored pivot with that column's range, the
//!   edge's ends and its cached coboundary, so enumerating that coboundary or reading
//!   that column costs no further miss), a hash map only for further pivots with the same
//!   latest edge. During each merge the slot of the next pivot is prefetched; that pivot
//!   is found by a walk of at most 8 keys over the heads of the working and the added
//!   column, since the smaller of their second keys, a guess, is the next pivot in only
//!   24 % of the additions with smooth weights at N = 20,000 and 100,000 (63 % with
//!   uniform): the reduction, in one process, N = 100,000 smooth 212.8 → 199.5 and 201.2
//!   → 187.7 ms, uniform 1,336 → 1,283; N = 20,000 smooth 27.0 → 27.6 and 32.2 → 30.7,
//!   uniform 234 → 229 and 196 → 191 (at N = 1,000 uniform, before that graph's reduction
//!   went over triangle ids, the walk cost more: 2.09 → 2.27). The bars are made once the
//!   reduction is done, the weight, input id and ends of each pivot's edges fetched 8
//!   columns ahead rather than read at random as each column finished (N = 100,000 smooth
//!   reduction 209.9, 219.0, 212.9 → 205.2, 206.9, 201.1 ms, builds alternated).
//! * **Short sorts by rank**: the lower triangles of an edge in the bit-row pass (5 on
//!   average at N = 120; since the component test only the kept ones, most often one) and
//!   each coboundary enumerated from the rows (16 keys on average) hold distinct keys; up
//!   to 32 of them, each is written at its rank, the count of keys below it, instead of
//!   an insertion sort that mispredicts about once a key (longer lists take the standard
//!   sort). Minima of the two sorts alternated in one process: the bit-row pass at N =
//!   120 0.178 → 0.160 ms smooth, 0.196 → 0.179 uniform (4,000 runs each); the reduction
//!   at N = 20,000 smooth 47.6 → 45.4 and 46.1 → 43.4 ms, uniform 328.8 → 323.6 and 345.5
//!   → 338.9; N = 100,000 smooth 243 → 233, uniform 1,741 → 1,710. The rank-order pass of
//!   mid-sized graphs sorts its kept 12-byte lower triangles with the standard sort:
//!   ranked, all of them sorted no faster (N = 1,000 pass 2.93 → 2.96 ms, and 2.75 → 2.86
//!   with the keys copied out first).
//! * **AVX2 coboundary enumeration** (x86-64 processors that have AVX2 and POPCNT,
//!   detected at run time, so one binary still runs on every x86-64): in graphs given the
//!   walk the coboundary of an apparent edge is the intersection of its ends' rows, eight
//!   neighbours of one row against eight of the other per step (the second block in eight
//!   lane rotations, which carry the partner arc's rank along), the keys of the common
//!   neighbours computed eight at a time and compacted through a table, and a 32-bit
//!   order key per triangle (its middle rank if its latest edge is the column's own, else
//!   its latest edge: distinct, and in the keys' order) lets the sort count the keys
//!   below each one eight per compare. The rows get eight entries of padding so that a
//!   step may load past a row's end (those lanes are masked). Both enumerations give the
//!   same keys (a unit test compares them on every edge of two graphs). On the 42,341
//!   coboundaries that the reduction at N = 20,000 smooth enumerates, taken in the
//!   reduction's order (a scratch benchmark, minima of 20 passes): enumeration and sort
//!   406.5 → 304.2 ns per coboundary, the enumeration alone 300.3 → 216.4, and with
//!   uniform weights (126,689 of them) 407.3 → 258.0; what is left is mostly waiting for
//!   the rows (in a profile a third of the function's samples sit on the instructions
//!   right after their first loads). The builds alternated four times, minima: N = 20,000
//!   smooth reduction 30.1 → 24.6 ms (total 60.4 → 54.3), uniform 188.6 → 160.2 (218.0 →
//!   187.5); twice at N = 100,000: smooth 175.1 → 157.9 (381.2 → 368.6), uniform 1,185 →
//!   1,136 (1,399 → 1,352). With it a build for this processor's whole instruction set
//!   (`-C target-cpu=x86-64-v3`) gains little or nothing (N = 20,000 totals 51.7 → 50.5
//!   ms smooth, 187.8 → 189.7 uniform; N = 1,000 1.99 → 2.02 and 4.63 → 4.79, builds
//!   alternated four times). The walk for the apparent pairs takes its steps with AVX2
//!   too (above).
//! * **Huge pages for the large buffers** (Linux): a workspace buffer of 4 MiB or more
//!   that has to grow is allocated afresh and advised (`madvise`, `MADV_HUGEPAGE`) to use
//!   2 MiB transparent huge pages before any of its pages is touched. The sort, the
//!   gather, the scatters, the triangle pass and the reduction read and write these
//!   buffers at random, and in 4 KiB pages those of the largest graphs span far more
//!   pages than a TLB holds (`AnonHugePages` in /proc/meminfo read 163,840 kB during a
//!   run at N = 100,000 smooth). This machine's kernel grants huge pages only on request
//!   (its `transparent_hugepage` setting is `madvise`, a common default). The references'
//!   compiled code asks for none (no `madvise` among the symbols of GUDHI's, giotto-ph's
//!   and ripser.py's libraries; numpy, which holds their input arrays, advises its large
//!   arrays the same way), and with the setting at `always` they ran no faster
//!   (Performance, below). The two builds alternated four times, minima: N = 100,000
//!   total smooth 361.9 → 339.5 ms (load 105.6 → 97.5), uniform 1,256 → 1,198; N =
//!   20,000, whose buffers are smaller, smooth 52.9 → 52.0, uniform 191.0 → 188.9.
//! * Batches of graphs run across threads with rayon, one workspace per thread; the
//!   results do not depend on the thread count (each graph is reduced sequentially).
//!
//! Left out, and why:
//!
//! * Dimension-2 columns: H2 is not needed, and H1 deaths come from the edge columns.
//! * A homology (twist) reduction: on flag complexes the cohomology route with apparent
//!   pairs leaves far fewer columns (Bauer 2021, §4).
//! * Positive-triangle pruning above 4,096 nodes, and with few columns above 512: the
//!   test needs the edges among the lower apices of every edge, and with a bit row per
//!   node (n²/8 bytes) or a per-vertex matrix of the edges among its neighbours it cost
//!   more than the shorter columns saved for smooth weights (N = 2,000 smooth: 12 → 18 ms
//!   with the bit rows; N = 20,000: the per-vertex matrix pass took 250 ms against the
//!   triangle pass's 42). Uniform weights would gain (N = 2,000: 50 → 37 ms; N = 20,000
//!   reduction 425 → 279 ms with the slow pass), so a cheaper test is the next step for
//!   large graphs. With the coboundaries written out the balance is the same (totals,
//!   both thresholds alternated in one process): N = 1,500 uniform 25.5 → 14.7 ms, 2,000
//!   41.5 → 18.7, 3,000 45.8 → 28.8, 5,000 77.4 → 54.4, but smooth 8.4 → 9.8, 10.2 →
//!   14.2, 13.2 → 16.2, 29.7 → 42.7. Testing each lower triangle against the first one's
//!   apex only (a mark of that apex's earlier neighbours instead of bit rows; at N =
//!   1,000 this keeps about half of the uniform saving: 545,361 → 277,710 keys merged,
//!   against 155,003 for the full test) gave N = 2,000 uniform 31.1 → 22.2, smooth 9.7 →
//!   12.2, and at N = 20,000 a pass of 121–145 ms against the triangle pass's 31–34
//!   (reduction smooth 42 → 19, uniform 292 → 178; totals smooth 99 → 168, uniform 354 →
//!   350): rank order visits the rows at random, and the appends go to lists with room
//!   for 54 MB (6,774,225 keys at N = 20,000 smooth, counted over the exported graph).
//! * Edge collapses or graph sparsification (Boissonnat–Pritam): they change which edges
//!   are paired, and the loss needs the actual birth and death edges.
//! * Approximate or truncated persistence: the crate is exact; ties are broken by a fixed
//!   total order (weight, then edge id), so identical input pairs identical edges.
//!
//! # Performance
//!
//! CPU milliseconds per diagram, one thread, random geometric graphs in a periodic box at
//! density 1 and mean degree 28 (seed 7; `generate::random_geometric_graph`), smooth
//! (distance + noise) and uniform weights. Ours: `cargo run --release -p topology
//! --example persistence_cputime` (release profile, opt-level 3; the process's CPU time,
//! `clock_gettime(CLOCK_PROCESS_CPUTIME_ID)`, the clock that the references'
//! `time.process_time()` reads, over blocks of repeated calls on a warm workspace, median
//! of the blocks; up to three stops ago it read the thread's schedstat, which moved in 4
//! ms scheduler ticks, hence round medians such as 44.000 in earlier tables). The
//! references, each through its fastest documented input path and timed on repeated calls
//! as well: giotto-ph 0.2.4 (`ripser_parallel`, `n_threads=1`, `collapse_edges=False`)
//! and ripser.py 0.6.15 (`ripser`, `distance_matrix=True`), both given a scipy sparse
//! matrix of d = 1 − w, and GUDHI 3.13 (a simplex tree filled by `insert_batch`, then
//! `expansion(2)` and `compute_persistence`); `benches/reference/compare.py DIR --repeat
//! K` on the graph written by `--example export -- N KIND 7 DIR`, `time.process_time()`
//! around each call, the median of K calls (K = 15 at N = 120, 5 at N = 1,000, 1 above;
//! `pip install gudhi giotto-ph ripser`, with numpy 2.4.6 and scipy 1.17.1 here). One
//! script, `benches/reference/back_to_back.sh` (summarised by `table.py` there), ran ours
//! and the references alternately (ours, then the three references on each kind, three
//! times, once at N = 100,000, then ours again); the table gives the medians over the
//! runs, for two runs of the script in a row (runs 1 and 2 of this stop, with the code of
//! 0dafa7b; later commits change comments and docs only). Box: 2-core AMD EPYC (Zen 2:
//! family 23, model 49) VM, shared and noisy, and slower in this stop's runs than in the
//! previous stop's (giotto-ph at N = 120 smooth 2.90 and 3.72 ms, against 2.71 and 2.68;
//! at N = 20,000 smooth 452 and 551 ms, against 428 and 394; at N = 100,000 smooth 3.07
//! and 4.04 s, against 2.50 and 2.68); whether a slow period slows ours and the
//! references alike cannot be told, so the ratios, taken within one run, are what compare
//! across stops. The kernel's transparent huge pages are set to `madvise` here: ours asks
//! for them for its large buffers (design note), the references' compiled code asks for
//! none. Five stops ago a third run with the setting at `always`, so that every process
//! got huge pages, left the picture as it was (ratios N = 120 14.33× smooth and 11.49×
//! uniform, N = 1,000 9.08× and 9.84×, N = 20,000 7.46× and 9.26×, N = 100,000 9.63× and
//! 9.36×; giotto-ph at N = 20,000 smooth 447 ms, N = 100,000 smooth 3,427 ms, within the
//! range of that stop's two runs). On x86-64 processors without AVX2 the coboundaries are
//! enumerated and the apparent pairs walked by the scalar code (design note), and the
//! graphs given the walk are slower by what those bullets give.
//!
//! | N | edges | triangles | smooth: ours | giotto-ph | ripser.py | GUDHI | ratio to the fastest | uniform: ours | giotto-ph | ripser.py | GUDHI | ratio to the fastest |
//! |---|---|---|---|---|---|---|---|---|---|---|---|---|
//! | 120 | 1,617 | 8,221 | 0.179 / 0.184 | 2.9 / 3.7 | 4.3 / 4.6 | 3.9 / 4.0 | **16.20× / 20.18×** | 0.268 / 0.275 | 10.1 / 10.5 | 14.0 / 14.1 | 4.4 / 4.5 | **16.31× / 16.45×** (GUDHI) |
//! | 1,000 | 13,861 | 75,942 | 1.81 / 1.85 | 20.9 / 20.9 | 33.1 / 34.1 | 46.6 / 42.7 | **11.58× / 11.30×** | 4.08 / 4.19 | 133 / 132 | 199 / 201 | 51.4 / 48.6 | **12.57× / 11.62×** (GUDHI) |
//! | 20,000 | 279,899 | 1,527,954 | 44.0 / 50.0 | 452 / 551 | 777 / 880 | 2,173 / 2,590 | **10.27× / 11.01×** | 175 / 208 | 2,000 / 2,128 | 2,910 / 3,076 | 2,649 / 2,996 | **11.41× / 10.25×** |
//! | 100,000 | 1,400,711 | 7,665,490 | 295 / 319 | 3,068 / 4,044 | 4,706 / 5,899 | 15,535 / 16,429 | **10.41× / 12.69×** | 1,081 / 1,164 | 11,816 / 12,738 | 16,211 / 16,998 | 20,198 / 19,990 | **10.93× / 10.95×** |
//!
//! **The 10× target is met in every cell of both runs, and of the four runs after them**
//! (runs 3–6, the same binaries; runs 5 and 6 after the fresh-clone checks): N = 120
//! 16.64×, 18.30×, 17.83×, 17.58× smooth (giotto-ph) and 16.83×, 16.11×, 16.30×, 16.94×
//! uniform (GUDHI), N = 1,000 11.50×, 12.93×, 11.46×, 12.25× and 11.57×, 13.29×, 12.01×,
//! 12.54×, N = 20,000 11.50×, 10.24×, 10.96×, 11.41× and 11.44×, 11.25×, 11.91×, 11.70×,
//! N = 100,000 11.44×, 10.36×, 10.89×, 11.40× and 10.59×, 12.36×, 11.14×, 11.54×. The
//! margins are thin in three cells: the lowest of the six runs are 10.24× at N = 20,000
//! smooth (ours 45.6 ms against giotto-ph's 467), 10.25× at N = 20,000 uniform and 10.36×
//! at N = 100,000 smooth, so a run in a quieter or a noisier period than these may still
//! fall below 10× there. Ours moves within a run: at N = 20,000 smooth its four timings
//! in run 2, before and between the references' runs, were 44.98, 55.79, 52.99 and 47.07
//! ms. The study's size takes 0.18–0.28 ms per diagram. Every diagram matched: GUDHI's
//! exactly (largest difference 0 in every dimension, essential and finite bars apart, in
//! all 40 comparisons of each run), giotto-ph's and ripser.py's within their float32
//! rounding (at most 2.98e-8), and `--example persistence_phases` (a hash of every bar's
//! creator, destroyer, values and edges, with and without the zero-length bars) gave the
//! same hashes for N = 120, 1,000, 20,000 and 100,000, both kinds, after every change
//! (and the unit test that forces each path checks every tuning against the others).
//!
//! Against the previous stop's table (the same script, its runs 3 / 4, with the code of
//! 4a70808): N = 120 16.22× / 16.11× smooth and 16.26× / 16.06× uniform, N = 1,000 10.38×
//! / 10.65× and 12.09× / 11.42×, N = 20,000 10.09× / 9.73× and 10.95× / 11.47×, N =
//! 100,000 9.89× / 10.48× and 10.83× / 10.82×; its runs 5 / 6 had N = 20,000 smooth at
//! 9.56× / 9.42× and N = 100,000 smooth at 11.82× / 9.75×. The code's share, from
//! `persistence_phases` with both builds alternated in one script (the previous stop's
//! last code, d483120, and this stop's 0dafa7b; minima of rounds of 2,000 runs at N =
//! 120, 200 at 1,000, 20 at 20,000, 5 at 100,000, in a noisy period): the walk at N =
//! 1,000 smooth 0.448 → 0.360 ms, N = 20,000 9.16 → 7.38 smooth and 8.95 → 7.88 uniform,
//! N = 100,000 54.4 → 38.5 and 51.9 → 45.9; totals N = 1,000 smooth 1.900 → 1.747 ms, N =
//! 20,000 smooth 45.44 → 42.97, N = 100,000 smooth 311.8 → 276.5 and uniform 1,109 →
//! 1,082; N = 120 and 1,000 uniform, given the rank-order pass, alike (0.170 → 0.177 and
//! 0.255 → 0.256 ms, 3.940 → 3.914); N = 20,000 uniform 162.7 → 176.5, its reduction,
//! whose code did not change, 141.6 → 156.1, which is the machine's noise. This stop's
//! changes (design note and commits): with AVX2, the walk for the apparent pairs takes
//! its steps eight at a time, the marks of the eight neighbours loaded into one vector.
//!
//! Ten stops ago the references were timed on one call each run (a first call) and
//! GUDHI's simplex tree was filled by a Python loop of `insert` calls; each now takes its
//! fastest documented path on repeated calls, as ours does and as a training loop would
//! call it. That made them faster at small sizes: GUDHI at N = 120 uniform 8.1 ms with
//! the loop against 4.7 with `insert_batch`, at N = 1,000 uniform 76 against 58 (medians
//! of 7 calls each); giotto-ph at N = 120 smooth 3.2–3.6 ms against 5.1–5.8 for the first
//! calls of the table then. ripser.py, which the issue names, is never the fastest here.
//!
//! Where the time goes (`--example persistence_phases`, wall clock, minimum of 2,000 runs
//! at N = 120, 200 at 1,000, 20 at 20,000, 5 at 100,000, after run 4 of the table and the
//! share script above, in this stop's slow period): N = 120 smooth load 0.046 ms, H0
//! 0.003, the rank-order pass 0.108, the reduction 0.021, total 0.179 (uniform: pass
//! 0.125, reduction 0.089, total 0.264); N = 1,000 smooth load 0.33, the walk 0.37,
//! reduction 1.02, total 1.76 (uniform: the rank-order pass 2.33, reduction 1.31, total
//! 4.01); N = 20,000 smooth load 11.5, H0 0.97, the walk 7.39, reduction 23.6, total 43.4
//! (uniform walk 8.1, reduction 157, total 177); N = 100,000 smooth load 102, walk 44,
//! reduction 136, total 288 (uniform reduction 964, total 1,126). The reduction is the
//! largest step wherever the walk runs (58 % of the total at N = 1,000 smooth, 54 % at N
//! = 20,000 smooth, where the load is 26 % and the walk 17 %), the rank-order pass at N =
//! 120 smooth (60 %) and N = 1,000 uniform (58 %); at N = 100,000 the load (sort, gather,
//! vertex order and rows) is 35 % of the smooth total.
//!
//! Tried and left out (each timed against the committed build, alternately, most of them
//! by switching code paths within one process): finding each edge's apparent partner by
//! walking the rank-ordered rows of its ends until their first common neighbour, instead
//! of the triangle pass (11–16 steps per edge, no fewer than the pass; N = 20,000 smooth
//! 99 → 105–118 ms); computing the positive triangles of an edge lazily when a coboundary
//! first meets it (N = 20,000 smooth 111 → 198 ms); a mark array instead of the row merge
//! in the coboundary enumeration (N = 20,000 reduction 46–48 → 53–54 ms); a heap switch
//! at 32, 64 or 128 keys now that the columns are shorter (all slower than 256 at N =
//! 120, none faster at N = 1,000); galloping from a ratio of 4, 16 or 32 instead of 8
//! (alike). Also tried: the bit-row pass without its sort (each pair of joined apices
//! marks the later one, or each apex stops at the first earlier one; no gain at N = 120
//! in three variants); bit rows up to 1,024 nodes with row positions from popcounts
//! instead of the n² table (N = 1,000 pass 2.0 → 3.3–3.9 ms); a branch-free triangle pass
//! with a sentinel arc (N = 20,000 32.6 → 41.8 ms) and one that reads the other arc's
//! rank from the mark (−2 %), both taken up seven stops ago after timing them again on
//! both kinds and at N = 100,000 (the sentinel since replaced by the compaction of the
//! candidates, above); merges into uncleared spare capacity (alike then; taken up three
//! stops ago, above); prefetching the weights gathered into rank order (−5 % of the load
//! at N = 100,000 only; taken up seven stops ago, with all three columns and then packed
//! records, above); 8-bit digits for the large edge sort (no faster); in the rank-order
//! pass, leaving the lower triangles unsorted (−4 % smooth, +2 % uniform at N = 1,000),
//! sorting packed 8-byte keys instead (alike) and scanning only the shorter of the two
//! row prefixes against a bit row (2.6 → 3.1 ms); merging the two row prefixes by rank so
//! that the lower triangles come out in filtration order with no sort (N = 1,000 pass
//! 2.90 → 3.33 ms smooth, 2.96 → 3.13 uniform: the merge's every step waits on the one
//! before); in the heap drain, an 11-bit radix sort of compacted keys (21–36 ns a key
//! against 12–15 for the comparison sort, at 256 to over 4,096 keys) and sorting each
//! radix-heap bucket alone (the buckets are ordered; N = 20,000 uniform reduction 313 →
//! 308 ms, N = 100,000 alike); carrying each edge's ends through the radix passes as an
//! 8-byte payload, so that only the weight is gathered into rank order (load at N =
//! 100,000 smooth 306 → 323 ms, N = 20,000 30.2 → 35.7); bit rows and the n² rank table
//! up to 1,024 nodes (4 MiB at N = 1,000, not cleared between graphs; N = 1,000 pass 3.90
//! → 6.60 ms smooth, 3.15 → 4.65 uniform; N = 400 smooth 0.85 → 1.02, uniform 1.46 →
//! 1.21). Nine stops ago, with the 256-key heap switch: a mark array in the coboundary
//! enumeration again (N = 20,000 smooth reduction 45.4 → 45.6 and 43.4 → 44.9 ms); the
//! branch-free triangle pass with a sentinel arc again, its arrays as slices (N = 20,000
//! smooth pass 30.0 → 31.6 and 29.6 → 29.3 ms; used since seven stops ago, and replaced
//! six stops ago); a one-ended merge below 64 keys (N = 120 uniform reduction 0.271 →
//! 0.269 ms, smooth 0.040 → 0.046) and galloping only from 64 keys (uniform 0.271 →
//! 0.277); the bit-row pass on slices instead of vectors (totals 0.511 → 0.498, 0.490 →
//! 0.499, 0.489 → 0.497 ms); a bit mask of the radix heap's occupied buckets instead of a
//! scan for the first one (N = 20,000 uniform reduction 283–301 → 296–328 ms in five
//! alternations of two variants); with the 4,096-key switch, galloping from a ratio of 4
//! or 16 instead of 8 (N = 1,000 uniform reduction 2.48 → 2.70 and 2.53, 2.57 → 2.72 and
//! 2.63 ms). Eight stops ago, the component test of the bit-row pass in the rank-order
//! pass of larger graphs, on the sorted lower triangles (apices joined when the bit row
//! of the edges before h says so): at N = 1,000 it merges fewer keys (uniform 155,003 →
//! 112,365, smooth 8,815 → 8,636), but with every pair of apices tested the pass cost
//! more than the reduction saved (totals, both variants alternated in one process: smooth
//! 3.56 → 4.51 and 3.52 → 4.23 ms, uniform 6.77 → 6.59 and 6.67 → 6.55), and with the
//! one-tetrahedron test first and the pairs tested only where it keeps two or more
//! triangles, no gain either (smooth 4.44 → 4.43 and 3.75 → 3.75 ms, uniform 7.56 → 7.93
//! and 7.08 → 7.19). Also that stop, for graphs above 1,024 nodes: dropping positive
//! triangles while a coboundary is enumerated from the rows (a triangle other than its
//! latest edge's apparent partner is dropped when its apex is joined, by an edge before
//! that latest edge, to the partner's apex; the test depends only on the triangle, so
//! every column drops the same rows). The same hashes, the same additions and far fewer
//! keys merged (N = 20,000 smooth 769,794 → 200,333, uniform 8,626,279 → 4,606,987), yet
//! a slower reduction in three variants, alternated in one process: with the partner's
//! apex per rank and a binary search in a row per key (smooth 36.2 → 38.9 ms, uniform 224
//! → 241), with stamped marks of the three rows concerned (38.8 → 43.7, 240 → 253), and
//! with the apex carried per arc through the row merge and tested against the common
//! neighbours that merge finds (36.6 → 43.2, 231 → 255): in the profile the enumeration
//! grew from 14 % to 30 % of the time at N = 20,000 uniform while the merges fell only
//! from 24 % to 11 %. And reducing up to 8 columns at once, each addition's slot and
//! column prefetched while the others step, the columns finishing in processing order so
//! that the pairs are the sequential ones (the same hashes): N = 20,000 uniform reduction
//! 237.5 → 239.4 ms (4 of 16 in flight: 238.9 → 228.3, 16 of 128: 235.2 → 237.1), and
//! slower where columns are short (N = 1,000 uniform 2.60 → 3.73, N = 120 uniform 0.200 →
//! 0.305). From earlier sessions: a heap switch at 1,024 keys (slower then; with the
//! current merges 1,024 and 4,096 both beat 256, above); heap-finished columns stored
//! unsorted; prefetching the next columns' rows; draining the heap by repeated pops; a
//! branch-free latest-edge select in the triangle pass (taken up six stops ago, with the
//! candidates compacted first, above); merges only, no heap (all slower or no gain).
//! Seven stops ago, for graphs above 1,024 nodes: writing each edge's upper-arc position
//! while the rows are built, so that the slots could read the proposals in rank order (N
//! = 100,000 pass 141.7, 131.9, 147.7 → 132.3, 131.9, 130.7 ms smooth, but the load 159,
//! 134, 145 → 174, 178, 170: the position array is a random write of its own; the array
//! by rank, above, needs none); the mark as a 4-byte rank and row offset instead of 8
//! bytes (N = 100,000 smooth pass 115.5 → 126.9 ms, N = 20,000 21.5 → 24.0, in one
//! process); the coboundary merge storing each step's two arc ranks and computing the
//! keys of the common neighbours only afterwards (N = 20,000 smooth reduction 39.5 → 39.0
//! and 36.8 → 36.5 ms, uniform 247 → 253 and 251 → 254); the arcs scattered by source in
//! two cache-friendly passes, buckets of consecutive sources first (N = 100,000 load 124
//! → 115 ms, but N = 20,000 14.2 → 16.1, and with 128, 512 or 2,048 buckets within the
//! noise at N = 100,000); the mark array of the triangle pass as a slice (alike). And a
//! measurement: the 32-byte pivot slot padded to 64 bytes made the reduction 9–13 %
//! slower at N = 20,000 (smooth 34.0 → 37.3 and 33.1 → 37.3 ms, uniform 231 → 252 and 226
//! → 246, builds alternated twice), so a 16-byte slot (the ends and the first stored
//! pivot moved out) may gain about half that.
//!
//! Six stops ago (builds alternated, or code paths switched in one process, minima):
//! the 16-byte slot, its cached range and first stored column moved to arrays by rank and
//! a bit of the apparent rank flagging the cache (the pass 2–7 % faster, building smaller
//! slots, but the reduction slower everywhere: N = 20,000 smooth 27.2 → 30.3 ms, uniform
//! 183 → 194, N = 100,000 uniform 1,178 → 1,338); in the coboundary enumeration, a mark
//! array instead of the row merge (N = 20,000 smooth reduction 26.3 → 26.7 and 28.0 →
//! 28.1 ms), prefetching both rows' lines first (26.3 → 25.9, 29.4 → 27.7, within the
//! noise), and walking the rows in rank order with stamped marks so that the keys come
//! out sorted (29.8 → 36.0 and 30.8 → 35.5: every arc of both rows is visited); the
//! enumerated keys ranked on their 32-bit later rank, which orders them, four at a time
//! (−1.5 % of the reduction in four comparisons; not worth its code); in the triangle
//! pass, a sentinel per residue of the node mod 8 so that consecutive non-triangles write
//! different entries (no gain, before the compaction), stopping each row at u's last
//! upper neighbour (12 % fewer candidates at N = 20,000, no faster), marks that need no
//! clearing (an arc outside u's row is stale; 13.8 → 14.1 and 13.7 → 14.2 ms), the
//! candidate loops in fixed chunks of 8 (13.5 → 17.3); prefetching the arcs' rows ahead
//! in both scatters of the load (−2 % of it at N = 100,000 in one process); the columns
//! listed before the reduction instead of a scan of every slot (−1.5 % of it at N =
//! 100,000, none at 20,000); prefetching each column's first pivot slot before its sort
//! (−1.3 % smooth, +4 % uniform); a working column of three sorted lists instead of two
//! (ratios 2, 4 and 8 all slower: N = 20,000 uniform reduction 169 → 180–195 ms) and one
//! merge instead of two when the recent list is empty (alike); merges writing into
//! uninitialised capacity (−4 % of the reduction at N = 1,000 uniform, alike at 20,000,
//! and it needs `unsafe`); 8-bit digits for the edge sort at N = 20,000 (load 13.0 → 14.6
//! ms); in the rank-order pass, moving the apices not joined to the partner's to the
//! front without a branch (smooth 1.40 → 1.46 ms, uniform 2.19 → 2.10).
//!
//! Five stops ago (the same methods): in the coboundary enumeration, the merge of the
//! two rows from both ends at once (N = 20,000 reduction, in one process, smooth 28.5 →
//! 29.2 ms, uniform 205.7 → 202.5) and the merge over slices without bounds checks (28.26
//! → 28.23, 170.07 → 170.10). A second call of the enumeration at each first addition,
//! its rows then in cache, cost 174 ns a call at N = 20,000 smooth (+6.3 ms over 36,225
//! calls; 135 ns uniform), about what the whole call costs: the merge of two rows of some
//! 28 arcs is bound by its own steps, not by memory; a second sort of the keys cost about
//! 90 ns a call. A temporary timer per column at N = 20,000 smooth found no class of
//! columns that dominates: the 49 essential columns took 8,352 additions and 17 % of the
//! reduction, the 42 with more than 100 additions 12 %, the 670 with 11–100 additions
//! 40 %, the 3,158 with 1–10 26 %, the 2,197 emergent pairs 5 %: an addition costs
//! 0.8–1.1 µs wherever it is. Also tried: in the triangle pass, prefetching the rows of
//! the next node's upper neighbours (pass 14.3 → 14.5 ms smooth, 14.8 → 15.1 uniform); in
//! the rank-order pass, scanning the shorter of the two row prefixes and marking the
//! longer, picked without a branch (N = 1,000 pass 1.302 → 1.308 ms, 2.072 → 2.084), and
//! the positive test without branches, every apex tested against every other (1.317 →
//! 2.159, 2.078 → 2.529) or only the test against the earlier apices (1.342 → 1.356,
//! 2.173 → 2.255); huge pages also for the buffers of 1–4 MiB (given 2 MiB of slack so
//! that they hold whole huge pages) and the cached and stored columns copied afresh when
//! they grow (builds alternated: N = 20,000 smooth 55.2 → 54.8 ms, uniform 200.6 → 195.7,
//! but N = 100,000 smooth 338.0 → 352.2, uniform 1,228 → 1,187); room for the bars
//! reserved before H0 and H1 (alike); 11-bit digits for the edge sort from 4,096 edges
//! instead of 65,536 (N = 1,000 load 0.418 → 0.411 ms, 0.4 % of the total); merges that
//! keep their output's length from call to call, so that only growth is zeroed (alike, as
//! the uncleared spare capacity before); the recent list merged into the bulk at an
//! eighth or a half of its length instead of a quarter (N = 1,000 uniform reduction 2.23
//! → 2.33 and 2.23 → 2.21 ms). A build for this processor (`-C target-cpu=native`: AVX2,
//! BMI, POPCNT) gave N = 20,000 totals 62.3 → 58.6 ms smooth, 234.9 → 225.3 uniform and
//! within 2 % at N ≤ 1,000 (builds alternated four times); it is left to the user, since
//! such binaries no longer run on every x86-64.
//!
//! Four stops ago (the same methods): the AVX2 intersection in the triangle pass too,
//! each arc's two upper rows intersected eight by eight and the latest edge and middle
//! rank picked eight at a time (N = 20,000 pass, in one process, smooth 15.0 → 17.7 and
//! 15.8 → 17.4 ms, uniform 14.6 → 17.7 and 15.9 → 18.4: short rows, many calls, and an
//! exit per call); prefetching every line of both rows at the start of the AVX2
//! enumeration (reduction 22.76 → 22.62 and 23.08 → 22.93 ms smooth, 162.2 → 160.8 and
//! 151.2 → 148.8 uniform: within 2 %); not caching the enumerated coboundaries, since
//! only 4,221 of the 40,446 apparent additions at N = 20,000 smooth add one a second time
//! (smooth 21.88 → 21.73 and 22.98 → 22.43 ms, uniform 164.8 → 163.8 and 161.2 → 164.5, N
//! = 100,000 smooth 131.6 → 131.4). For the merges, 12.6 % of the samples at N = 20,000
//! smooth (per run 38,323 merges of 2,815,869 keys and 21,301 galloping ones of
//! 1,001,129; with uniform weights 222,208 of 29,290,465 and 158,798 of 12,877,784), in a
//! scratch benchmark on random lists (the shorter of 8–80 keys, the longer up to seven
//! times that, a fifth of the keys in both, the data in cache): the committed merge 2.00
//! ns a key, a bitonic AVX2 merge of four keys with four (the next block picked without a
//! branch, the pairs cancelled in a second pass) 2.52, and a scalar merge from both ends
//! that keeps each input's next two keys in registers, so that no load sits in the chain
//! of compares, 2.89 (shorter lists of 4–20 keys: 2.33, 2.82, 3.16; 30–300 keys: 1.82,
//! 2.41, 2.74); galloping with inline copies instead of library calls, at ratios of 8–20,
//! cost the same as the committed galloping (2.12 and 2.13 ns a key), where copying both
//! lists whole costs 0.4. Of the same kind as the slices taken up four stops ago
//! (above), and no faster: H0's union-find on slices (N = 20,000 H0 1.716 → 1.728 ms
//! smooth, 1.607 → 1.517 uniform, builds alternated four times), the galloping merge
//! writing into a slice sized up front (slower: N = 20,000 uniform reduction 152.5 →
//! 165.8 ms, N = 1,000 uniform 2.000 → 2.065), and the rank-order pass's marks as one
//! 8-byte word instead of two 4-byte ones (N = 1,000 pass 1.303 → 1.320 ms smooth, 2.096
//! → 2.091 uniform).
//!
//! Three stops ago (builds alternated, minima of the phase times): in the triangle
//! pass, the two arc offsets packed into the mark so that a candidate costs two stores
//! instead of three (N = 20,000 pass 12.72 → 13.57 ms smooth, 12.74 → 13.64 uniform), a
//! bit row of u's upper neighbours tested per candidate instead of the 8-byte mark, the
//! mark read only for the triangles (12.79 → 13.29, 12.80 → 13.23), the proposals of the
//! two halves of a node's triangles interleaved, two chains of minimum updates instead of
//! one (12.56 → 13.28, 12.61 → 13.37), and the candidate loop without bounds checks
//! (12.56 → 12.43 smooth, 12.70 → 12.69 uniform: not worth `unsafe`); the vertex order
//! read off H0's unions, each component a list and the two lists joined at each union (a
//! single-linkage order, no depth-first search: N = 20,000 smooth total 44.80 → 44.21 ms,
//! its load 10.34 → 9.75, but uniform 163.8 → 168.9, the pass 12.98 → 13.41 and the
//! reduction 139.8 → 144.4, and N = 100,000 uniform 1,045 → 1,070, the pass 73.8 → 82.9);
//! an apparent coboundary cached only on its second addition (N = 20,000 reduction 21.11
//! → 20.99 ms smooth, 142.2 → 143.7 uniform); the long edge sort split first by the top
//! byte (256 buckets) and each bucket sorted in cache by 8-bit passes (N = 20,000 load
//! 10.06 → 11.06 ms smooth, 9.96 → 10.86 uniform; N = 100,000 88.2 → 85.8 and 87.2 →
//! 88.0); the buffers written in full before they are read kept from graph to graph
//! instead of refilled (slower, above); local vectors instead of the workspace's fields
//! in the depth-first search, the row bounds and the row starts (N = 20,000 load 10.58 →
//! 10.53 ms smooth, 10.42 → 10.55 uniform); huge-page advice from 2 MiB instead of 4 (the
//! process held the same 10 MiB of huge pages, `AnonHugePages` in /proc, and the times
//! were alike); an apparent coboundary enumerated straight into the cache instead of
//! copied there from scratch (N = 20,000 reduction 19.64 → 19.59 ms smooth, 131.0 → 129.9
//! uniform; N = 100,000 116.3 → 115.9, 803.6 → 805.5); the two-ended merge skipping its
//! final move when no key cancelled (N = 1,000 reduction 0.177 → 0.173 ms smooth, 1.788 →
//! 1.801 uniform); in the rank-order pass, h's own coboundary list written in one run,
//! its fill read once (N = 1,000 pass 1.301 → 1.333 ms smooth, 2.061 → 2.104 uniform).
//! Temporary timers at N = 20,000 smooth (minima of 20 runs) split the load at 7123eca
//! into the sort 2.75 ms, the check and gather 2.38, the vertex order 1.38 (in a second
//! build, at 317d52e: the forest-mark scan since removed 0.27, the forest's scatter 0.19,
//! the search 0.45, the relabelling 0.56), the arcs by source 1.89, the rows by neighbour
//! 1.30 and the row bounds with the duplicate check 0.59; at b24ee65 the sort into making
//! and counting the items 0.89, its two passes 1.37 and the scan for runs 0.36; and at
//! 42724d4 the triangle pass into the enumeration 11.26 ms and the slots 1.59 (1.68
//! uniform). Temporary counters in the working column at N = 20,000 smooth: 43,341
//! additions merged 0.77 million added keys with 1.12 million keys of the recent list,
//! 15,182 rebuilds of the bulk moved 1.74 million and 6,116 finishes 0.44 million, some
//! 4.1 million keys through merges for 0.77 million added (uniform, the radix heap's
//! columns apart: 212,459 additions, 8.56 million added keys, 8.12 million recent, 19.2
//! million in 101,440 rebuilds, 4.48 million in finishes).
//!
//! Two stops ago (builds alternated, minima of the phase times, unless said otherwise): a
//! walk over both ends' rank-ordered rows at once, the marks set from whichever row has
//! the smaller next rank, until the first common neighbour (3.07 million steps at N =
//! 20,000 smooth, 11 per edge, against 1.7 million for the walk kept; pass 13.75 → 17.73
//! ms in one run); the row offsets and lengths of an edge's ends in its pivot slot
//! instead of the ends (N = 20,000 reduction 20.75 → 20.08 ms smooth in one round of
//! builds and 20.01 → 20.41 in another, N = 100,000 smooth 122.2 → 119.7 but the pass,
//! which builds the slots, 72.6 → 74.5); 16-byte slots without the ends, a cached
//! column's length stored before its keys and the ends prefetched with the slot (pass
//! 8.55 → 8.18 ms, but reduction 20.2 → 21.7 smooth and 136.2 → 144.0 uniform at N =
//! 20,000, 843.5 → 900.2 at N = 100,000 uniform); the range of a coboundary written by
//! the rank-order pass kept in the slot (N = 1,000 uniform reduction 1.784 → 1.839); the
//! coboundary enumerated with marks on one row instead of the AVX2 merge (cycles of the
//! enumeration, a temporary counter: N = 20,000 14.1 → 13.7 million, N = 100,000 97.0 →
//! 104.9 million); prefetching the rows of the predicted next pivot's edge, through its
//! ends, before the merge (reduction N = 20,000 smooth 21.2 → 23.6 ms, uniform 134.5 →
//! 150.6); prefetching the rows of the next column to reduce, a column ahead (N = 20,000
//! smooth 20.16 → 20.58, uniform 137.0 → 135.7, N = 100,000 smooth 123.6 → 120.5: within
//! the noise); the recent list merged into the bulk at ratios 2, 3, 6 or 8 instead of 4
//! (N = 1,000 uniform reduction 1.815, 1.818, 1.858, 1.898 against 1.817; N = 20,000
//! smooth 2, 6, 8: 21.38, 20.79, 21.25 against 21.12); the merge inlined (N = 1,000
//! uniform 1.830 → 1.815, N = 20,000 smooth 21.46 → 21.59), its short tails copied by
//! loops instead of library calls (alike); in the rank-order pass, the test of an apex
//! against the earlier ones as an AND of its bit row with a bit set of the apices (N =
//! 1,000 uniform pass 2.11 → 3.83 ms) or without a branch (2.097 → 2.157); in the walk, a
//! prefetch of the next edge's row (8.56 → 8.58) and, for rows of at least 8 arcs, the
//! first steps without the test for the row's end (8.46 → 8.57); the arcs scattered by
//! source through blocks of vertices in two passes of 12-byte records (N = 20,000 load
//! 10.9 → 13.0 ms, N = 100,000 87–94 → 97). Temporary timers and counters: at N = 20,000
//! smooth the reduction loop spends 11 % on the columns' first enumerations, 41 % on the
//! added columns (42,341 enumerations of 14.4 keys on average, about 350 cycles each in
//! the AVX2 intersection and 115 in the sort) and 43 % on the additions (recent merges
//! 9.5 million cycles, rebuilds of the bulk 8.2 million); the load splits into the row
//! starts 0.44 ms, the relabelling 0.62, the depth-first search 0.46, the forest's
//! scatter 0.17, the arcs by source (row starts included) 1.90 and the rows by neighbour
//! 1.40 (N = 100,000: 3.2, 3.5, 3.5, 1.2, 27.7 and 11.6), and the slots take 0.83 ms
//! (3.7). At N = 1,000 uniform the additions are 74 % of the reduction loop, and the
//! rank-order pass spends 40 % marking and scanning the rows' prefixes and 42 % on the
//! positive-triangle tests (65,229 tests against the partner's apex, 26,113 scans over
//! 294,544 earlier apices); the exact component test of the bit-row pass would keep
//! 14,334 lower triangles there instead of 18,660 (smooth 12,865 instead of 13,007).
//!
//! The previous stop (builds alternated, minima of the phase times): the apparent
//! coboundary enumerated straight into the cache, timed again (N = 20,000 smooth
//! reduction 20.35 → 19.99, 20.73 → 21.00 and 19.86 → 19.73 ms in three rounds, uniform
//! 133.7 → 131.5; N = 100,000 117.9 against 119.7 smooth, 776.1 against 774.0 uniform:
//! alike, as three stops ago); the edge sort of mid-sized graphs on two 11-bit digits
//! instead of two of 12 bits (N = 20,000 load 10.20 → 10.36 ms smooth, 10.17 → 10.47
//! uniform); the edges written to their ranks as they are checked up to 2^19 edges
//! instead of 2^18, which takes in N = 20,000 (load 10.07 → 10.01 ms smooth, 10.11 → 9.91
//! uniform, in one round: not clear of the noise); with the reduction over triangle ids,
//! the rank-order pass without its scans over the earlier apices, every triangle not
//! joined to the partner's apex kept (N = 1,000 uniform pass 2.225 → 2.221 ms, but
//! reduction 1.194 → 1.775), and that pass for every graph of 513–4,096 nodes, the
//! sampled share ignored (N = 1,000 smooth total 1.746 → 1.894 ms, the pass 0.426 → 1.382
//! against the walk, the reduction 0.972 → 0.158); in the walk, a prefetch of the row and
//! the result slot of the edge four arcs ahead (N = 100,000 smooth pass 44.29 → 44.20 ms,
//! N = 20,000 8.43 → 8.44). Temporary timers (minima of 9 runs) split the load at N =
//! 100,000 smooth into the sort 22.1 ms (making and counting the items 5.3, its three
//! passes about 6.0, 6.0 and 3.4, the runs 1.1), the check 4.8, the gather 14.8, the
//! vertex order 7.5, the arcs by source 23.3 and the rows by neighbour 12.4; at N =
//! 20,000 smooth (minima of 20) into the sort 2.66, the check 0.97, the gather 1.50, the
//! vertex order 1.16, the arcs by source 1.87 and the rows by neighbour with the row
//! bounds and the duplicate flag 1.91. A profile (`perf record`, N = 100,000 uniform,
//! before the slot change) put 42 % of the reduction loop's own samples on the first read
//! of an added column, 17 % on the read of its pivot's slot and 14 % on the read of its
//! range, which the slot now holds; the AVX2 enumeration spends 42 % of its samples on
//! the first loads of its two rows. At N = 1,000 uniform, before its reduction went over
//! ids, library copies were 8.4 % of the samples, 4.1 points of them in the merge's tails
//! and 3.3 in copies of whole columns (a column's first keys, a reduced column stored).
//!
//! This stop (builds alternated, minima of the phase times, at N = 20,000 unless said
//! otherwise): the working column as up to 32 sorted runs of an arena of keys (the
//! column's own coboundary and the added columns' keys) whose sum mod 2 it is, an
//! addition appending its runs instead of merging them and the pivot the smallest head
//! held an odd number of times, the runs merged into one once there are 32 (reduction
//! 22.06 → 30.68 ms smooth, 137.6 → 281.4 uniform, three rounds; merged in pairs, level
//! by level, 23.45 → 31.52 and 150.4 → 218.2, two rounds; with the last two runs also
//! merged whenever the last is at least half as long as the one before, so that their
//! lengths fall geometrically, 21.11 → 26.43 and 150.5 → 202.3, and at a quarter or at
//! equal length 25.28 and 26.28 against 21.01 smooth): temporary counters found 186,565
//! searches for a pivot over 2.65 million heads at smooth weights (14 heads a search) and
//! 912 merges of 543,141 keys, and a profile put 8 % of the samples on the pivots' slots,
//! whose reads no merge now hides; the working column as a set of keys indexed by their
//! latest edge (an array by rank holding one key per latest edge, a bit set of those
//! ranks with a second level to find the smallest, the further keys with the same latest
//! edge in a sorted list), so that an addition flips each key in or out and no coboundary
//! needs sorting (reduction 24.39 → 51.52 ms smooth, 139.6 → 501.7 uniform, three rounds:
//! 884,424 flips at smooth weights, 154,807 of them removals from the list, whose mean
//! length was 368); with room for four keys per latest edge in the array 21.73 → 45.23
//! and 143.9 → 365.3, and with every added key's entry prefetched before the flips 20.48
//! → 42.25 (room for two: 46.21) and 132.7 → 334.9 (375.4), two rounds each (in a profile
//! of the variant with room for four, 55 % of the flips' samples sat on the first read of
//! the entry, in an array of 4.5 MB read at random, where a merge runs over short lists
//! in cache); in the AVX2 walk, a prefetch of the row of the edge two or four arcs ahead
//! (pass 7.71 → 8.06 and 8.23 ms smooth, 7.46 → 7.74 and 7.81 uniform, three rounds); the
//! pivot slots written with non-temporal stores (pass 6.98 → 8.55 ms smooth, reduction
//! 21.1 → 22.3; N = 100,000 pass 39.5 → 51.7, reduction 131.0 → 137.7; three rounds); the
//! rows by neighbour as one array of (neighbour, rank) pairs instead of two arrays, so
//! that the second scatter writes one line per arc (load 10.44 → 10.08 ms smooth and
//! 10.87 → 10.30 uniform in three rounds, but 10.99 → 11.12 smooth in four more, and the
//! reduction at N = 1,000 smooth 0.952 → 0.987 in four, the AVX2 enumeration splitting
//! each block of pairs with two shuffles); an addition merged straight into the bulk when
//! the recent list is empty and the added column more than a quarter of the bulk
//! (reduction 20.89 → 20.81 ms smooth, 136.0 → 138.0 uniform); and the reduction's test
//! of each rank for an apparent partner read from the 4-byte array by rank rather than
//! the 32-byte slots (reduction 23.67 → 24.67 ms smooth, 155.6 → 159.6 uniform, four
//! rounds in a noisy period). Temporary counters at N = 20,000 smooth (the reduction's
//! code is the previous stop's): of the 6,116 columns reduced, 2,198 needed no addition,
//! and the 142 with 64 or more additions made 19,024 of the 43,341 additions and ended
//! with 49,192 keys (the 46 with 128–255 additions with 279 each), so the long reductions
//! are of short columns with many cancellations.
//!
//! Next steps, not done: every cell is at 10× or more in the six runs of this stop, but
//! by only 2.4–3.6 % in the lowest run of three of them (N = 20,000 both kinds, N =
//! 100,000 smooth), so a few per cent more would keep them clear of the machine's swings.
//! At N = 20,000 smooth the reduction is about half the total, its additions and its
//! enumerations of apparent coboundaries costing about the same; the two other forms of
//! the working column tried this stop (runs appended instead of merged, a set indexed by
//! latest edge) were slower than merging short sorted lists in cache, so a gain there has
//! to come from fewer keys moved per addition or from cheaper enumerations, whose sort
//! (about 115 cycles of 465 for 14 keys, a count of the keys below each) could be a
//! sorting network. At N = 100,000 the reduction waits on memory: each addition reads its
//! pivot's slot and then the added column, two dependent misses, the next pivot known
//! only once the column is read. Reducing several columns at once, each one's misses
//! behind the others' steps, was tried eight stops ago (above: no gain at N = 20,000
//! uniform, slower where columns are short) but not timed at N = 100,000, where the
//! misses weigh most. The scatter of the arcs by source (23.3 ms there) is the load's
//! largest step, bound by random writes. The graphs of the rank-order pass, reduced over
//! ids, spend most of their time in the pass (N = 1,000 uniform 2.33 of 4.01 ms); its
//! positive-triangle tests are about half of it, and the exact component test would cut a
//! further 23 % of the lower triangles kept.
//!
//! # Crates
//!
//! The algorithm is written here rather than taken from a general persistence crate: the
//! shortcuts above work on the graph itself (adjacency rows, edge ranks), a generic
//! boundary-matrix reduction would have to store every triangle column (about 7.4 million
//! at N = 100,000, mean degree 28), and the loss needs the birth and death *edges*. rayon
//! batches graphs; arrow and parquet (through `shared`) read and write the tables.

#![warn(missing_docs)]

pub mod distance;
pub mod error;
pub mod generate;
pub mod io;
pub mod loss;
pub mod matching_loss;
pub mod persistence;
pub mod stage;
pub mod summary;

pub use distance::{Ground, Matching, bottleneck, optimal_matching, wasserstein};
pub use error::{Error, Result};
pub use loss::{
    LossConfig, LossTerm, LossWorkspace, Normalisation, TopoLoss, chain_normalisation, gradient_normalised,
    loss_of_diagram, normalise, topo_loss, topo_loss_batch,
};
pub use matching_loss::{MatchLoss, MatchTerm, match_gradient, match_loss};
pub use persistence::{
    Bar, Diagram, GraphRef, PersistenceOptions, Simplex, Stats, Workspace, persistence, persistence_batch,
};
pub use summary::{Summary, summarise};
