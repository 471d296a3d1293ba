"""Global assembly of the coupled model: shell + solids + ties + electrodes -> FEModel.

Physical DOFs u = [shell DOFs | solid part 1 u DOFs | solid part 2 u DOFs | ...] (each solid part
3 per node, ``3*node + comp``). Constraints are eliminated *exactly* by a sparse transformation
u = T r (no penalty): a tied solid node's displacement is the shell's surface-point displacement
(``fem.elements.shell.surface_point_map``: u = u_mid + ζ h/2 (θ × d)), clamped DOFs are dropped. Reduced
matrices are Tᵀ K T, Tᵀ M T, Tᵀ G T; the condensed piezoelectric stiffening and Θ
(:mod:`fem.assembly.electrodes`) are added/mapped the same way. Sign convention: :mod:`fem.assembly.model`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from gyrofem.fem.assembly.electrodes import condense_part, potential_unknowns
from gyrofem.fem.errors import GyrofemInputError
from gyrofem.fem.assembly.model import FEModel, ModelInfo, SuperelementSummary
from gyrofem.fem.elements.solid import assemble_solid


def selection_transform(n: int, removed: np.ndarray) -> sp.csr_matrix:
    """T (n × n_kept) keeping all DOFs except ``removed`` (u = T r; removed DOFs are zero)."""
    keep = np.setdiff1d(np.arange(n), np.asarray(removed, dtype=np.int64))
    return sp.csr_matrix((np.ones(keep.size), (keep, np.arange(keep.size))), shape=(n, keep.size))


def _dense_block(n: int, rows: np.ndarray, block: np.ndarray) -> sp.csr_matrix:
    R, C = np.meshgrid(rows, rows, indexing="ij")
    return sp.csr_matrix((block.ravel(), (R.ravel(), C.ravel())), shape=(n, n))


def solid_piezo_model(points, elements, material, poling=None, grounded_nodes=(), electrodes: dict | None = None,
                      fixed_dofs=(), meta: dict | None = None, potentials: str = "condensed") -> FEModel:
    """FEModel of a single solid part (tests, examples): ``electrodes`` net name -> node indices.

    ``grounded_nodes`` have φ = 0; ``fixed_dofs`` (u DOFs 3*node+comp) are clamped.
    ``potentials``: "condensed" — interior potentials eliminated into a dense stiffening block
    (:func:`fem.assembly.electrodes.condense_part`; r = u); "unknowns" — kept as sparse unknowns
    (:func:`fem.assembly.electrodes.potential_unknowns`): r = [u; φ̃_i], K the symmetric saddle matrix, M
    and G zero on φ̃_i, Θ (zero on φ̃_i) and C the condensed route's (same equations, exact;
    ``model.info.potential_dofs`` and ``potential_nodes`` name them and recover
    φ_i = φ̃_i − Y v; ``T`` maps r to the physical u only).
    """
    if potentials not in ("condensed", "unknowns"):
        raise GyrofemInputError(f"potentials = '{potentials}' is unknown (use 'condensed' or 'unknowns')")
    points = np.asarray(points, float)
    mats = assemble_solid(points, elements, material, poling)
    n = 3 * len(points)
    names = tuple(electrodes or {})
    if names and mats.K_uphi is None:
        raise GyrofemInputError("electrodes given on a non-piezoelectric part")
    T = selection_transform(n, np.asarray(fixed_dofs, dtype=np.int64))
    el_nodes = {j: np.asarray(electrodes[nm], dtype=np.int64) for j, nm in enumerate(names)}
    info = {"solid_points": points}
    if names and potentials == "unknowns":
        pu = potential_unknowns(mats.K_uphi, mats.K_phiphi, np.asarray(grounded_nodes, dtype=np.int64), el_nodes, len(names))
        ni, nk = pu.interior.size, T.shape[1]
        Te = sp.block_diag([T, sp.identity(ni)], format="csr")
        zero = sp.csr_matrix((ni, ni))
        Ke = (Te.T @ pu.saddle(mats.K) @ Te).tocsr()
        info.update(potential_dofs=np.arange(nk, nk + ni), potential_nodes=pu.interior,
                    blocked_potential=pu.blocked_potential)
        return FEModel(M=(Te.T @ sp.block_diag([mats.M, zero]) @ Te).tocsr(), K=((Ke + Ke.T) * 0.5).tocsr(),
                       G=(Te.T @ sp.block_diag([mats.G, zero]) @ Te).tocsr(), theta=Te.T @ pu.theta_extended(),
                       capacitance=pu.capacitance, net_names=names, T=sp.hstack([T, sp.csr_matrix((n, ni))], format="csr"),
                       info=ModelInfo(**info), meta=dict(meta or {}))
    K = mats.K
    theta = np.zeros((n, len(names)))
    C = np.zeros((len(names), len(names)))
    if names:
        cp = condense_part(mats.K_uphi, mats.K_phiphi, np.asarray(grounded_nodes, dtype=np.int64), el_nodes, len(names))
        K = (K + _dense_block(n, cp.udofs, cp.K_add)).tocsr()
        theta[cp.udofs] = cp.theta
        C = cp.capacitance
    return FEModel(M=(T.T @ mats.M @ T).tocsr(), K=(T.T @ K @ T).tocsr(), G=(T.T @ mats.G @ T).tocsr(),
                   theta=T.T @ theta, capacitance=C, net_names=names, T=T,
                   info=ModelInfo(**info), meta=dict(meta or {}))


# ---------------------------------------------------------------------------------------------
# the resonator
# ---------------------------------------------------------------------------------------------

def _face_nodes(part, name: str) -> np.ndarray:
    if name in part.face_sets:
        return np.unique(np.asarray(part.face_sets[name], dtype=np.int64))
    if name in part.node_sets:
        return np.unique(np.asarray(part.node_sets[name], dtype=np.int64))
    raise GyrofemInputError(f"solid part '{part.name}': no face or node set '{name}' "
                            f"(have {sorted(set(part.face_sets) | set(part.node_sets))})")


def ceramic_index(part) -> int | None:
    """1-based ceramic number of a part named ``ceramic_<k>``, else None."""
    if part.name.startswith("ceramic_"):
        try:
            return int(part.name.split("_", 1)[1])
        except ValueError:
            return None
    return None


def _tie_transform(n_shell: int, offsets: dict, sizes: dict, ties, shell_mesh) -> tuple[sp.csr_matrix, np.ndarray]:
    """T_tie (n_phys × n_indep): tied solid DOFs follow the shell surface point; returns T and the
    indices (in physical numbering) of the independent DOFs (columns). ``sizes``: DOFs per part."""
    from gyrofem.fem.elements.shell import surface_point_map
    n_phys = n_shell + sum(sizes.values())
    dependent = np.zeros(n_phys, bool)
    rows, cols, vals = [], [], []
    seen = set()
    for tie in ties:
        if tie.solid_part not in offsets:
            raise GyrofemInputError(f"tie '{tie.name}': unknown solid part '{tie.solid_part}'")
        if getattr(tie, "coupling", "rigid") == "distributing":
            continue                    # the shell follows the solid instead: _apply_distributing_ties
        nodes = np.asarray(tie.solid_nodes, dtype=np.int64)
        keep = np.array([(tie.solid_part, int(k)) not in seen for k in nodes], bool)
        seen.update((tie.solid_part, int(k)) for k in nodes)
        nodes = nodes[keep]
        if nodes.size == 0:
            continue
        A = surface_point_map(shell_mesh, np.asarray(tie.shell_nodes)[keep], np.asarray(tie.zeta, float)[keep]).tocoo()
        phys = offsets[tie.solid_part] + (3 * nodes[:, None] + np.arange(3)).ravel()
        dependent[phys] = True
        rows.append(phys[A.row]); cols.append(A.col); vals.append(A.data)
    indep = np.flatnonzero(~dependent)
    col_of = -np.ones(n_phys, np.int64)
    col_of[indep] = np.arange(indep.size)
    # identity for independent DOFs; shell DOFs are all independent and come first
    rows.append(indep); cols.append(np.arange(indep.size)); vals.append(np.ones(indep.size))
    R = np.concatenate(rows)
    C = np.concatenate(cols)
    # tied rows reference shell DOFs (physical index == column index for the shell block)
    return sp.csr_matrix((np.concatenate(vals), (R, C)), shape=(n_phys, indep.size)), indep


def _base_superelement(part, case, ties, cutoff_hz, symmetry=True, foot_ties=()):
    """Craig–Bampton superelement of the base part (``fem.assembly.superelement``) on the nodes it shares
    with the wall (its tie sets' nodes, or the wall ring of its :class:`meshes.types.FootTie`),
    clamped on its ``clamp`` face; the ties re-indexed onto the superelement's interface nodes
    (its local DOFs 3·j + c, j the interface index). The foot ties keep the part's numbering
    (their faces carry the geometry; fem/assembly/assemble.py maps their rows)."""
    import dataclasses

    from gyrofem.fem.progress import log, stage
    from gyrofem.fem.assembly.superelement import part_superelement
    own = [np.asarray(t.solid_nodes, dtype=np.int64) for t in ties if t.solid_part == part.name]
    own += [np.asarray(t.ring_nodes, dtype=np.int64).ravel() for t in foot_ties if t.solid_part == part.name]
    if not own:
        raise GyrofemInputError(f"solid part '{part.name}': a superelement needs a tie set to the shell")
    iface = np.unique(np.concatenate(own))
    clamp = _face_nodes(part, "clamp") if ("clamp" in part.face_sets or "clamp" in part.node_sets) else np.zeros(0, np.int64)
    with stage(f"base superelement ({len(part.points)} nodes -> {iface.size} interface nodes + modes below "
               f"{cutoff_hz:g} Hz)"):
        se = part_superelement(part, case.material(part.material), iface, clamp, cutoff_hz, symmetry=symmetry,
                               log=lambda msg: log("  generation pass, " + msg))
    if se.meta.get("cache_hit"):
        log(f"  base superelement from the cache ({se.meta.get('cache')}; GYROFEM_CACHE_DIR=off regenerates)")
    elif se.meta.get("cache"):
        log(f"  base superelement cached in {se.meta.get('cache')}")
    local = -np.ones(len(part.points), np.int64)
    local[se.interface_nodes] = np.arange(len(se.interface_nodes))
    new_ties = [dataclasses.replace(t, solid_nodes=local[np.asarray(t.solid_nodes, dtype=np.int64)])
                if t.solid_part == part.name else t for t in ties]
    return se, new_ties


def _glue_coincident(parts, offsets, tol) -> list[tuple[np.ndarray, np.ndarray]]:
    """Pairs (slave phys DOFs, master phys DOFs) for coincident nodes of different non-piezo parts."""
    from scipy.spatial import cKDTree
    pairs = []
    elastic = [p for p in parts if p.poling is None]
    for i, a in enumerate(elastic):
        ta = cKDTree(a.points)
        for b in elastic[i + 1:]:
            d, j = ta.query(b.points, distance_upper_bound=tol)
            hit = np.isfinite(d)
            if np.any(hit):
                bn, an = np.flatnonzero(hit), j[hit]
                pairs.append(((offsets[b.name] + (3 * bn[:, None] + np.arange(3))).ravel(),
                              (offsets[a.name] + (3 * an[:, None] + np.arange(3))).ravel()))
    return pairs


@dataclass(frozen=True)
class _Physical:
    """Step 1–3 result: the block-diagonal physical matrices u = [shell | part 1 | part 2 | ...]."""
    K: sp.csr_matrix
    M: sp.csr_matrix
    G: sp.csr_matrix
    n_shell: int
    offsets: dict            # part name -> first physical DOF
    sizes: dict              # part name -> physical DOFs
    ceramics: dict           # ceramic number -> (part, SolidMatrices)
    superelements: dict      # part name -> Superelement
    ties: tuple              # shell-solid ties (re-indexed onto superelement interfaces)
    base_model: str | None

    @property
    def n_phys(self) -> int:
        return self.n_shell + sum(self.sizes.values())


@dataclass(frozen=True)
class _Electrodes:
    """Step 4 result: one electrode per ceramic on the physical DOFs (before the wiring into nets)."""
    K_add: sp.csr_matrix | None  # condensed route: Σ dense stiffening blocks (None: nothing to add)
    theta: np.ndarray            # Θ_el (n_phys × electrodes)
    capacitance: np.ndarray      # C_el (electrodes × electrodes) [F]
    L_cols: tuple                # sparse route: coupling columns of the interior potentials
    K_ii: tuple                  # sparse route: −K_φφ blocks of the interior potentials
    potential_nodes: dict        # sparse route: part name -> (interior nodes, Y)
    route: str                   # "condensed" or "unknowns"
    criterion: dict              # the "auto" route's entry counts


def _shell_matrices(resonator_mesh, case):
    """Step 1: shell wall K, M, G with its point masses (added, or removed from the elements at the
    site) and edge springs (5 DOFs per node)."""
    from gyrofem.fem.progress import stage
    from gyrofem.fem.elements.shell import ShellMaterial, assemble_shell, edge_springs, point_mass_matrices
    shell_mesh = resonator_mesh.shell
    steel = case.material(shell_mesh.material or case.cylinder.material)
    with stage(f"assembling shell ({len(shell_mesh.elements)} quad9)"):
        sh = assemble_shell(shell_mesh, ShellMaterial(steel.youngs_modulus, steel.poisson_ratio, steel.density))
    Ks, Ms, Gs = sh.K, sh.M, sh.G
    lumped = [p for p in resonator_mesh.point_masses if getattr(p, "removal", "point") != "elements"]
    removed = [(i, -p.mass, p.shell_node) for i, p in enumerate(resonator_mesh.point_masses)
               if getattr(p, "removal", "point") == "elements" and p.mass != 0.0]
    if lumped:
        Mp, Gp = point_mass_matrices(shell_mesh, lumped)
        Ms, Gs = Ms + Mp, Gs + Gp
    if removed:         # material taken from the elements at each site (fem.assembly.removal)
        from gyrofem.fem.assembly.removal import removal_matrices
        dM, dG, _ = removal_matrices(shell_mesh, ShellMaterial(steel.youngs_modulus, steel.poisson_ratio, steel.density),
                                     removed, where=f"{case.source}: imperfections.point_masses")
        Ms, Gs = Ms + dM, Gs + dG
    for end, edge in (("base", "base_edge"), ("lip", "lip_edge")):
        sup = getattr(case.supports, end)
        if sup.kind == "springs":
            Ks = Ks + edge_springs(shell_mesh, edge, sup.k_u, sup.k_v, sup.k_w, sup.k_rot)
    return sh.ndof, Ks, Ms, Gs


def _superelements(parts, case, ties, foot_ties):
    """Step 2: the base part replaced by its Craig–Bampton superelement when ``[base] model =
    "superelement"`` and its mesh is cyclically symmetric. Returns (superelements, ties re-indexed
    onto the interface, base model description)."""
    base = getattr(case, "base", None)
    base_model = None if base is None else base.model
    superelements = {}
    if base is None or base.model != "superelement":
        return superelements, ties, base_model
    from gyrofem.fem.assembly.superelement import symmetry_order
    for p in parts:
        if p.name == "base" and p.poling is None:
            sym = symmetry_order(p.points, p.elements)
            if sym[0] < 2:
                # a base meshed on an imperfect wall's foot (a [base] model = "solid" mesh) is
                # not symmetric: the direct Craig-Bampton generation (54k-DOF constraint modes,
                # ~40 s) would cost more than the solid base in one solve, so it stays solid
                base_model = "solid (base mesh not cyclically symmetric: superelement skipped)"
                from gyrofem.fem.progress import log
                log("base mesh not cyclically symmetric (meshed on an imperfect wall's foot): the full solid "
                    "base is used")
                continue
            superelements[p.name], ties = _base_superelement(p, case, ties, base.superelement_cutoff_hz, sym,
                                                             foot_ties)
            base_model = "superelement"
    return superelements, ties, base_model


def _physical_matrices(resonator_mesh, case, foot_ties) -> _Physical:
    """Steps 1–3: shell, superelements, solid parts; the DOF layout; block-diagonal K, M, G."""
    from gyrofem.fem.progress import stage
    n_shell, Ks, Ms, Gs = _shell_matrices(resonator_mesh, case)
    parts = list(resonator_mesh.solids)
    superelements, ties, base_model = _superelements(parts, case, list(resonator_mesh.ties), foot_ties)
    offsets, sizes = {}, {}
    off = n_shell
    for p in parts:
        ndof_p = superelements[p.name].ndof if p.name in superelements else 3 * len(p.points)
        offsets[p.name], sizes[p.name] = off, ndof_p
        off += ndof_p
    blocks_K, blocks_M, blocks_G = [Ks], [Ms], [Gs]
    ceramics = {}
    with stage(f"assembling {len(parts)} solid part(s)"):
        for p in parts:
            if p.name in superelements:
                se = superelements[p.name]
                blocks_K.append(sp.csr_matrix(se.K)); blocks_M.append(sp.csr_matrix(se.M))
                blocks_G.append(sp.csr_matrix(se.G))
                continue
            mats = assemble_solid(p.points, p.elements, case.material(p.material), p.poling)
            blocks_K.append(mats.K); blocks_M.append(mats.M); blocks_G.append(mats.G)
            if mats.K_uphi is not None:
                k = ceramic_index(p)
                if k is None:
                    raise GyrofemInputError(f"piezoelectric solid part '{p.name}' is not named ceramic_<k>")
                ceramics[k] = (p, mats)
    return _Physical(K=sp.block_diag(blocks_K, format="csr"), M=sp.block_diag(blocks_M, format="csr"),
                     G=sp.block_diag(blocks_G, format="csr"), n_shell=n_shell, offsets=offsets, sizes=sizes,
                     ceramics=ceramics, superelements=superelements, ties=tuple(ties), base_model=base_model)


def _electrodes(phys: _Physical, potentials: str) -> _Electrodes:
    """Step 4: each ceramic's ``electrode_inner`` face grounded, ``electrode_outer`` its electrode;
    interior potentials condensed into dense blocks or kept as sparse unknowns (``potentials``)."""
    from gyrofem.fem.progress import stage
    cer_ids = sorted(phys.ceramics)
    n_el, n_phys = len(cer_ids), phys.n_phys
    theta_el = np.zeros((n_phys, n_el))
    C_el = np.zeros((n_el, n_el))
    criterion = {"dense_entries": int(sum((3 * len(phys.ceramics[k][0].points)) ** 2 for k in cer_ids)),
                 "stiffness_entries": int(phys.K.nnz)}
    if potentials == "auto":
        potentials = "condensed" if criterion["dense_entries"] <= criterion["stiffness_entries"] else "unknowns"
    L_cols, K_ii, pot_nodes, extra = [], [], {}, []
    with stage(f"condensing potentials of {n_el} ceramic(s)" if potentials == "condensed"
               else f"potentials of {n_el} ceramic(s) as sparse unknowns"):
        for j, k in enumerate(cer_ids):
            p, mats = phys.ceramics[k]
            off = phys.offsets[p.name]
            args = (mats.K_uphi, mats.K_phiphi, _face_nodes(p, "electrode_inner"), {j: _face_nodes(p, "electrode_outer")}, n_el)
            if potentials == "unknowns":
                pu = potential_unknowns(*args)
                Lc = pu.L.tocoo()
                L_cols.append(sp.csr_matrix((Lc.data, (off + Lc.row, Lc.col)), shape=(n_phys, pu.interior.size)))
                K_ii.append(pu.K_ii)
                theta_el[off:off + pu.theta.shape[0]] += pu.theta
                C_el += pu.capacitance
                pot_nodes[p.name] = (pu.interior, pu.blocked_potential)
                continue
            cp = condense_part(*args)
            rows = off + cp.udofs
            extra.append(_dense_block(n_phys, rows, cp.K_add))
            theta_el[rows] += cp.theta
            C_el += cp.capacitance
    return _Electrodes(K_add=sum(extra) if extra else None, theta=theta_el, capacitance=C_el, L_cols=tuple(L_cols),
                       K_ii=tuple(K_ii), potential_nodes=pot_nodes, route=potentials, criterion=criterion)


def _glue_transform(T_tie, indep, glue, n_phys):
    """Coincident nodes of different steel solids share their DOFs: slave columns of ``T_tie``
    replaced by the master's (exact elimination)."""
    col_of = -np.ones(n_phys, np.int64)
    col_of[indep] = np.arange(indep.size)
    S = sp.identity(indep.size, format="lil")
    drop = []
    for slave, master in glue:
        ok = (col_of[slave] >= 0) & (col_of[master] >= 0)
        for s_, m_ in zip(col_of[slave][ok], col_of[master][ok]):
            S[s_, s_] = 0.0
            S[s_, m_] = 1.0
            drop.append(s_)
    S = S.tocsr()
    keep = np.setdiff1d(np.arange(indep.size), drop)
    return (T_tie @ S[:, keep]).tocsr(), indep[keep]


def _constraint_transform(phys: _Physical, resonator_mesh, case) -> sp.csr_matrix:
    """Step 5: u = T r for the conforming constraints — shell–solid ties (+ glue of coincident
    steel solids), the shell's clamped/simply supported edges, the solids' ``clamp`` faces."""
    from gyrofem.fem.elements.shell import constraint_basis
    shell_mesh, n_shell, n_phys = resonator_mesh.shell, phys.n_shell, phys.n_phys
    parts = list(resonator_mesh.solids)
    T_tie, indep = _tie_transform(n_shell, phys.offsets, phys.sizes, phys.ties, shell_mesh)
    glue = _glue_coincident([p for p in parts if p.name not in phys.superelements], phys.offsets,
                            tol=1e-9 * max(1.0, float(np.ptp(shell_mesh.mid))))
    if glue:
        T_tie, indep = _glue_transform(T_tie, indep, glue, n_phys)
    shell_constraints = []
    for end, edge in (("base", "base_edge"), ("lip", "lip_edge")):
        kind = getattr(case.supports, end).kind
        if kind in ("clamped", "simply-supported", "simply-supported-axial"):
            shell_constraints.append((edge, kind))
    Ts = constraint_basis(shell_mesh, shell_constraints) if shell_constraints else sp.identity(n_shell, format="csr")
    solid_cols = indep[indep >= n_shell]
    clamp = np.zeros(n_phys, bool)
    for p in parts:
        if p.name in phys.superelements:
            continue                    # its clamp is inside the superelement
        if "clamp" in p.face_sets or "clamp" in p.node_sets:
            nodes = _face_nodes(p, "clamp")
            clamp[phys.offsets[p.name] + (3 * nodes[:, None] + np.arange(3)).ravel()] = True
    keep_solid = ~clamp[solid_cols]
    n_kept = int(keep_solid.sum())
    Tsol = sp.csr_matrix((np.ones(n_kept), (np.flatnonzero(keep_solid), np.arange(n_kept))),
                         shape=(solid_cols.size, n_kept))
    return (T_tie @ sp.block_diag([Ts, Tsol], format="csr")).tocsr()


def _apply_distributing_ties(T, phys: _Physical, resonator_mesh):
    """Step 5b: the distributing shell–solid ties (``TieSet.coupling = "distributing"``: the shell
    on the wall's stub, :func:`fem.assembly.foot_tie.apply_distributing`), after the conforming
    constraints; returns (T, statistics per tie)."""
    from gyrofem.fem.assembly import foot_tie
    info = {}
    for tie in phys.ties:
        if getattr(tie, "coupling", "rigid") != "distributing":
            continue
        if tie.solid_part in phys.superelements:
            raise GyrofemInputError(f"tie '{tie.name}': a distributing tie on a superelement is not supported")
        T, info[tie.name] = foot_tie.apply_distributing(T, resonator_mesh.shell, tie, phys.offsets[tie.solid_part])
    return T, info


def _apply_foot_ties(T, phys: _Physical, resonator_mesh, foot_ties, rigid_ring: bool):
    """Step 6: the non-conforming foot ties (:mod:`fem.assembly.foot_tie`), applied after the other
    constraints — the shell's foot, or the wall's solid stub (the tie's ``dependent_part``), on the
    base's wall ring; returns (T, statistics per tie)."""
    from gyrofem.fem.assembly import foot_tie
    from gyrofem.fem.progress import log, stage
    parts = {p.name: p for p in resonator_mesh.solids}
    foot_info = {}
    for ft in foot_ties:
        part = parts.get(ft.solid_part)
        if part is None:
            raise GyrofemInputError(f"tie '{ft.name}': unknown solid part '{ft.solid_part}'")
        ring = np.asarray(ft.ring_nodes, dtype=np.int64)
        if part.name in phys.superelements:
            iface = phys.superelements[part.name].interface_nodes
            local = -np.ones(len(part.points), np.int64)
            local[iface] = np.arange(len(iface))
            ring = local[ring]
        ring_rows = phys.offsets[part.name] + 3 * ring[:, :, None] + np.arange(3)
        if ft.dependent_part:                # the wall's solid stub on the base (meshes.base.build_wall_stub)
            dp = parts.get(ft.dependent_part)
            if dp is None or dp.name in phys.superelements:
                raise GyrofemInputError(f"tie '{ft.name}': unknown dependent solid part '{ft.dependent_part}'")
            dn = np.asarray(ft.dependent_nodes, dtype=np.int64)
            with stage(f"tying the wall's stub ({len(dn)} nodes) to the base's wall ring ({len(ring)} lines)"):
                T, foot_info[ft.name] = foot_tie.apply_solid(T, ft, part.points, dp.points[dn], ring_rows,
                                                             phys.offsets[dp.name] + 3 * dn[:, None] + np.arange(3))
            continue
        with stage(f"tying the wall's foot ({len(ft.shell_nodes)} nodes) to the base's wall ring ({len(ring)} lines)"):
            T, foot_info[ft.name] = foot_tie.apply(T, resonator_mesh.shell, ft, part.points, ring_rows, phys.n_shell,
                                                   rigid_ring=rigid_ring)
        if foot_info[ft.name]["lines_without_foot_node"]:
            log(f"  {foot_info[ft.name]['lines_without_foot_node']} of the base's {len(ring)} lattice lines carry no "
                "foot node: the foot tie is less accurate there (fem/assembly/foot_tie.py)")
    return T, foot_info


def _reduce(T, phys: _Physical, el: _Electrodes):
    """Step 7 (``phys.K`` already holds the condensed stiffening): Tᵀ K T, Tᵀ M T, Tᵀ G T (symmetrised, G skew), Tᵀ Θ_el; on the sparse route the
    interior potentials appended: r = [r_mech; φ̃_i], K = [[Tᵀ K T, Tᵀ L], [Lᵀ T, −K_ii]], no mass,
    Coriolis or Θ on φ̃_i. Returns (K, M, G, Θ_el, T, potential DOF indices or None)."""
    from gyrofem.fem.progress import stage
    with stage(f"reducing to {T.shape[1]} DOFs"):
        Tt = T.T.tocsr()
        Kr = (Tt @ phys.K @ T).tocsr(); Mr = (Tt @ phys.M @ T).tocsr(); Gr = (Tt @ phys.G @ T).tocsr()
        Kr = ((Kr + Kr.T) * 0.5).tocsr(); Mr = ((Mr + Mr.T) * 0.5).tocsr(); Gr = ((Gr - Gr.T) * 0.5).tocsr()
        theta_r = Tt @ el.theta
        potential_dofs = None
        if el.L_cols:
            nm, ni = T.shape[1], sum(kk.shape[0] for kk in el.K_ii)
            TL = (Tt @ sp.hstack(list(el.L_cols), format="csr")).tocsr()
            Kr = sp.bmat([[Kr, TL], [TL.T, -sp.block_diag(list(el.K_ii))]], format="csr")
            Mr = sp.block_diag([Mr, sp.csr_matrix((ni, ni))], format="csr")
            Gr = sp.block_diag([Gr, sp.csr_matrix((ni, ni))], format="csr")
            theta_r = np.vstack([theta_r, np.zeros((ni, theta_r.shape[1]))])
            T = sp.hstack([T, sp.csr_matrix((T.shape[0], ni))], format="csr")
            potential_dofs = np.arange(nm, nm + ni)
    return Kr, Mr, Gr, theta_r, T, potential_dofs


def _wiring(case, cer_ids, electrode_level: bool):
    """Step 8: electrodes wired into the case's nets, v_electrode = W v_net, q_net = Wᵀ q_electrode;
    ceramics wired to no net keep their own floating electrode ``ceramic_<k>``. Returns (net names,
    W, roles)."""
    n_el = len(cer_ids)
    if electrode_level or not case.nets:
        names = tuple(f"ceramic_{k}" for k in cer_ids)
        return names, np.eye(n_el), {n: "none" for n in names}
    wired = {k for net in case.nets for k in net.members}
    groups = [(net.name, tuple(net.members), net.role) for net in case.nets]
    groups += [(f"ceramic_{k}", (k,), "none") for k in cer_ids if k not in wired]
    names = tuple(g[0] for g in groups)
    W = np.zeros((n_el, len(names)))
    for j, (name, members, _) in enumerate(groups):
        for k in members:
            if k not in cer_ids:
                raise GyrofemInputError(f"net '{name}': ceramic {k} is not in the mesh")
            W[cer_ids.index(k), j] = 1.0
    return names, W, {g[0]: g[2] for g in groups}


def _superelement_summaries(phys: _Physical, parts) -> dict:
    by_name = {p.name: p for p in parts}
    return {name: SuperelementSummary(
        interface_nodes=int(len(se.interface_nodes)), modes=int(se.n_modes), cutoff_hz=se.cutoff_hz,
        symmetry_order=int(se.symmetry_order),
        mode_frequencies_hz=tuple(float(f) for f in np.sort(se.mode_frequencies_hz)),
        generation_s=float(se.meta.get("generation_s", 0.0)), cache_hit=bool(se.meta.get("cache_hit", False)),
        solid_dofs_replaced=int(3 * len(by_name[name].points)))
        for name, se in phys.superelements.items()}


def assemble(resonator_mesh, case, *, electrode_level: bool = False, foot_rigid_ring: bool = True,
             potentials: str = "auto") -> FEModel:
    """Assemble the coupled model of a :class:`meshes.types.ResonatorMesh` for ``case``.

    The steps, each a function of this module:

    1. shell wall (``fem.elements.shell.assemble_shell``) with point masses (or material removed
       from the elements at a site, :mod:`fem.assembly.removal`) and edge springs
       (``case.supports`` kind "springs") — :func:`_shell_matrices`;
    2. with ``[base] model = "superelement"`` the part ``base`` replaced by its Craig–Bampton
       superelement (:mod:`fem.assembly.superelement`): its physical DOFs are then [u of the tied
       interface nodes, fixed-interface modal coordinates η], and the clamp is inside it —
       :func:`_superelements`;
    3. the solid parts (:mod:`fem.elements.solid`) and the block-diagonal physical matrices
       u = [shell | part 1 | part 2 | ...] — :func:`_physical_matrices`;
    4. the electrodes: each ceramic's ``electrode_inner`` face grounded, its ``electrode_outer``
       face its electrode, interior potentials condensed or kept — :func:`_electrodes`;
    5. the conforming constraints, eliminated exactly by u = T r (no penalty): shell–solid ties,
       coincident steel solids glued, the shell's clamped/simply supported edges by its
       constraint basis, the stem's ``clamp`` face — :func:`_constraint_transform`;
    6. a base meshed on its own lattice tied by the mesh's ``foot_ties`` (the wall's foot the
       dependent side, :mod:`fem.assembly.foot_tie`; ``foot_rigid_ring=False``: its
       distributing variant, for studies) — :func:`_apply_foot_ties`;
    7. the reduced matrices Tᵀ K T, Tᵀ M T, Tᵀ G T and Θ — :func:`_reduce`;
    8. the wiring of the electrodes into the case's nets (``electrode_level=True`` keeps one
       "net" per ceramic: ``ceramic_<k>``) — :func:`_wiring`.

    ``potentials``: "condensed" eliminates each ceramic's interior potentials into a dense block
    on its displacement DOFs (:func:`fem.assembly.electrodes.condense_part`); "unknowns" keeps them as
    sparse unknowns after the mechanical DOFs (:func:`fem.assembly.electrodes.potential_unknowns`):
    r = [r_mech; φ̃_i] (φ̃ the induced potential), K the symmetric saddle matrix, M, G, T and Θ
    zero on φ̃_i, Θ and C the condensed route's — the same equations exactly;
    ``model.info.potential_dofs`` their indices. "auto" (default)
    condenses while the dense blocks (Σ k² for k displacement DOFs per ceramic) hold no more
    entries than the rest of K, i.e. at most double the stored stiffness, and keeps the potentials
    as unknowns beyond. Reference devices: 8 × 315² = 0.79 M against 1.4-2.2 M, condensed (numbers
    unchanged); ceramics refined to 1215 DOFs: 11.8 M dense entries, K 3.3× the sparse route's,
    assembly + pair 2-3× slower; at 3549 DOFs the dense route runs out of memory (bench/piezo_routes.py).
    ``model.info.potentials`` records the route taken, ``model.info.potentials_criterion`` the counts.
    """
    from gyrofem.fem.elements.shell import translation_map
    if potentials not in ("auto", "condensed", "unknowns"):
        raise GyrofemInputError(f"potentials = '{potentials}' is unknown (use 'auto', 'condensed' or 'unknowns')")
    shell_mesh = resonator_mesh.shell
    foot_ties = tuple(getattr(resonator_mesh, "foot_ties", ()))
    phys = _physical_matrices(resonator_mesh, case, foot_ties)
    el = _electrodes(phys, potentials)
    if el.K_add is not None:                 # the condensed stiffening joins K (the old K is freed)
        phys = replace(phys, K=(phys.K + el.K_add).tocsr())
    T = _constraint_transform(phys, resonator_mesh, case)
    T, dist_info = _apply_distributing_ties(T, phys, resonator_mesh)
    T, foot_info = _apply_foot_ties(T, phys, resonator_mesh, foot_ties, foot_rigid_ring)
    foot_info.update(dist_info)
    Kr, Mr, Gr, theta_el_r, T, potential_dofs = _reduce(T, phys, el)
    cer_ids = sorted(phys.ceramics)
    names, W, roles = _wiring(case, cer_ids, electrode_level)
    info = ModelInfo(shell_points=shell_mesh.mid, shell_translation=(translation_map(shell_mesh) @ T[:phys.n_shell]).tocsr(),
                     n_shell_dofs=phys.n_shell, part_offsets=dict(phys.offsets), part_sizes=dict(phys.sizes),
                     ceramics=tuple(cer_ids), wiring=W, electrode_theta=theta_el_r,
                     electrode_capacitance=el.capacitance, base_model=phys.base_model,
                     superelements=_superelement_summaries(phys, resonator_mesh.solids),
                     superelement_objects=dict(phys.superelements), foot_ties=dict(foot_info),
                     potential_dofs=potential_dofs, potential_nodes=dict(el.potential_nodes) if el.L_cols else {},
                     potentials=el.route, potentials_criterion=el.criterion)
    meta = {"quality_factor": getattr(case.damping, "quality_factor", None), "case": case.name,
            "n_physical_dofs": phys.n_phys}
    return FEModel(M=Mr, K=Kr, G=Gr, theta=np.asarray(theta_el_r @ W), capacitance=W.T @ el.capacitance @ W,
                   net_names=names, net_roles=roles, T=T, info=info, meta=meta)


def rewire(model: FEModel, nets: dict, roles: dict | None = None) -> FEModel:
    """The same structure with other nets: ``nets`` name -> ceramic numbers (from the electrode-level
    Θ and C kept in ``model.info``): Θ_net = Θ_el W, C_net = Wᵀ C_el W (exact)."""
    cer = list(model.info.ceramics)
    W = np.zeros((len(cer), len(nets)))
    for j, members in enumerate(nets.values()):
        for k in members:
            if k not in cer:
                raise GyrofemInputError(f"net '{list(nets)[j]}': ceramic {k} is not in the model")
            W[cer.index(k), j] = 1.0
    return replace(model, theta=model.info.electrode_theta @ W,
                   capacitance=W.T @ model.info.electrode_capacitance @ W,
                   net_names=tuple(nets), net_roles=dict(roles or {n: "none" for n in nets}),
                   info=replace(model.info, wiring=W))
