"""The generators of ``dataset sim``'s training objects, one per family (see :mod:`.sim_generators`), and
the draw of an object from them (:func:`make_object`).

Sizes are those of real household objects, in metres; tools and flat items lie with their long
axis along x and are centred on the object origin. Each generator names the sites its
category's rule grasps (``reasoning_templates.yaml``): across the body of cups, cans, bottles and
jars; across a mug's handle; radially across a bowl's wall at the rim; across the handle of
tools, never their blade, tip, prongs or bristles; through the centre of balls and round fruit;
across the narrow axis of boxes, markers, remotes and cases; by a finger ring for scissors.
Whether the Franka Hand can really make a grasp there is checked afterwards, from the parts.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from rtgrasp_robot.dataset.sim_generators import (
    GENERATORS,
    MAX_FOOTPRINT_DRAWS,
    MAX_FOOTPRINT_M,
    Draft,
    GraspSite,
    SimObject,
    across_x,
    along_x,
    ball,
    box,
    colour,
    footprint_radius_m,
    generator,
    grey,
    lying,
    round_site,
    upright,
)
from rtgrasp_robot.objects.object_set import CylinderPart, HollowCylinderPart, ObjectSpec, PartSpec
from rtgrasp_robot.sim.mjcf import part_volume_m3


def _u(rng: np.random.Generator, low: float, high: float) -> float:
    return float(rng.uniform(low, high))


def _edge(radius_m: float) -> GraspSite:
    """A round body grasped at its edge, closing through it: one finger lands on the body."""
    return across_x(radius_m)


# ---------------------------------------------------------------------- containers
@generator("mug")
def _mug(rng: np.random.Generator) -> Draft:
    r, h = _u(rng, 0.032, 0.048), _u(rng, 0.075, 0.115)
    t_radial, t_across = _u(rng, 0.008, 0.015), _u(rng, 0.008, 0.016)
    gap = 0.0 if rng.random() < 0.4 else _u(rng, 0.008, 0.022)
    top = h - _u(rng, 0.003, 0.014)
    height = _u(rng, 0.045, min(0.08, top - 0.012))
    x_bar = r + gap + t_radial / 2
    parts: list[PartSpec] = [upright(r, h), box((t_radial, t_across, height), (x_bar, 0.0), top - height)]
    if gap:
        strut = gap + t_radial / 2 + 0.003
        centre = (r - 0.003 + strut / 2, 0.0)
        parts += [box((strut, t_across, t_radial), centre, top - t_radial), box((strut, t_across, t_radial), centre, top - height)]
    handle_grasps = ((0.0, 0.0), (-t_radial / 5, 0.0), (t_radial / 5, 0.0), (0.0, -0.2), (0.0, 0.2))
    positives = tuple(GraspSite((x_bar + dx, 0.0), (x_bar + dx, 0.0), math.pi / 2 + dyaw) for dx, dyaw in handle_grasps)
    negatives = (across_x(x_bar), GraspSite((0.0, 0.0), (0.0, 0.0), math.pi / 2))
    return Draft("mug_loop" if gap else "mug_bar", "mug", tuple(parts), colour(rng), 650.0, positives, negatives)


@generator("cup")
def _cup(rng: np.random.Generator) -> Draft:
    r_top, h = _u(rng, 0.026, 0.037), _u(rng, 0.06, 0.12)
    r_base = r_top * _u(rng, 0.7, 1.0)
    sections = int(rng.integers(1, 4))
    parts = [upright(r_base + (r_top - r_base) * (k + 1) / sections, h / sections, bottom_z=k * h / sections) for k in range(sections)]
    paper = rng.random() < 0.3
    rgb = colour(rng, saturation=(0.0, 0.12), value=(0.85, 0.98)) if paper else colour(rng)
    return Draft(
        "cup", "cup", tuple(parts), rgb, 120.0, (round_site(),), (_edge(r_top),), alpha=1.0 if paper or rng.random() < 0.7 else 0.75
    )


def _bottle_sections(rng: np.random.Generator) -> list[tuple[float, float]]:
    """(radius, length) of body, shoulder, neck and cap [m]."""
    r_body = _u(rng, 0.024, 0.036)
    r_neck = _u(rng, 0.011, 0.015)
    return [
        (r_body, _u(rng, 0.11, 0.2)),
        (max(r_body * _u(rng, 0.6, 0.8), r_neck + 0.003), _u(rng, 0.015, 0.03)),
        (r_neck, _u(rng, 0.015, 0.04)),
        (r_neck + _u(rng, 0.001, 0.004), _u(rng, 0.01, 0.02)),
    ]


@generator("bottle")
def _bottle(rng: np.random.Generator) -> Draft:
    sections = _bottle_sections(rng)
    rgb, alpha = colour(rng, hue=(0.3, 0.65), saturation=(0.2, 0.7), value=(0.5, 0.95)), 0.7 if rng.random() < 0.5 else 1.0
    r_body, length_body = sections[0]
    if rng.random() < 0.7:
        parts, bottom = [], 0.0
        for radius, length in sections:
            parts.append(upright(radius, length, bottom_z=bottom))
            bottom += length
        return Draft("bottle", "bottle", tuple(parts), rgb, 900.0, (round_site(),), (_edge(r_body),), alpha)
    total = sum(length for _, length in sections)
    parts, x = [], -total / 2
    for radius, length in sections:
        parts.append(CylinderPart(pos=(x + length / 2, 0.0, r_body), radius=radius, height=length, axis="x"))
        x += length
    body_x0 = -total / 2
    positives = (along_x(body_x0 + 0.25 * length_body, body_x0 + 0.75 * length_body),)
    return Draft("lying_bottle", "bottle", tuple(parts), rgb, 900.0, positives, (across_x(body_x0 + length_body / 2),), alpha)


@generator("can")
def _can(rng: np.random.Generator) -> Draft:
    r, h = _u(rng, 0.026, 0.037), _u(rng, 0.06, 0.16)
    r_lid, h_lid = r - _u(rng, 0.003, 0.006), _u(rng, 0.006, 0.012)
    rgb = colour(rng, value=(0.4, 0.95))
    if rng.random() < 0.75:
        parts = (upright(r, h), upright(r_lid, h_lid, bottom_z=h))
        return Draft("can", "can", parts, rgb, 1000.0, (round_site(),), (_edge(r),))
    x0 = -(h + h_lid) / 2
    parts = (
        CylinderPart(pos=(x0 + h / 2, 0.0, r), radius=r, height=h, axis="x"),
        CylinderPart(pos=(x0 + h + h_lid / 2, 0.0, r), radius=r_lid, height=h_lid, axis="x"),
    )
    return Draft("lying_can", "can", parts, rgb, 1000.0, (along_x(x0 + 0.25 * h, x0 + 0.75 * h),), (across_x(x0 + h / 2),))


@generator("jar")
def _jar(rng: np.random.Generator) -> Draft:
    r, h = _u(rng, 0.028, 0.037), _u(rng, 0.06, 0.13)
    r_neck = r - _u(rng, 0.002, 0.006)
    r_lid = min(r_neck + _u(rng, 0.0, 0.004), 0.037)
    h_neck, h_lid = _u(rng, 0.006, 0.012), _u(rng, 0.012, 0.025)
    parts = (upright(r, h), upright(r_neck, h_neck, bottom_z=h), upright(r_lid, h_lid, bottom_z=h + h_neck))
    alpha = 0.75 if rng.random() < 0.5 else 1.0
    return Draft("jar", "jar", parts, colour(rng, saturation=(0.1, 0.6)), 1100.0, (round_site(),), (_edge(r),), alpha)


@generator("bowl")
def _bowl(rng: np.random.Generator) -> Draft:
    """A bowl wider than the gripper, hollow, grasped at the rim: one pad inside the wall, one outside."""
    outer, height = _u(rng, 0.05, 0.075), _u(rng, 0.04, 0.07)
    t = _u(rng, 0.0052, 0.007)
    ring = outer - t / 2
    parts: list[PartSpec] = [HollowCylinderPart(pos=(0.0, 0.0, height / 2), radius=outer, height=height, wall=t, floor=0.006, name="rim")]
    rim_phase = _u(rng, 0.0, 2 * math.pi)
    positives = tuple(
        GraspSite((ring * math.cos(a), ring * math.sin(a)), (ring * math.cos(a), ring * math.sin(a)), a)
        for a in (rim_phase + 2 * math.pi * k / 12 for k in range(12))
    )
    negatives = (GraspSite((0.0, 0.0), (0.0, 0.0), rim_phase), GraspSite((0.0, 0.0), (0.0, 0.0), rim_phase + math.pi / 2))
    return Draft("bowl", "bowl", tuple(parts), colour(rng, saturation=(0.2, 0.8)), 1800.0, positives, negatives)


# ---------------------------------------------------------------------- tools with a handle
def _handle_tool(
    handle: tuple[float, float, float],
    head: tuple[float, float, float],
    rng: np.random.Generator,
    kind: str,
    category: str,
    rgb: tuple[float, float, float],
    density: float,
) -> Draft:
    """A flat tool: a handle box along -x and a head box along +x, both lying on the table.

    Args:
        handle: (length, width, thickness) [m].
        head: (length, width, thickness) [m].
    """
    total = handle[0] + head[0]
    x0 = -total / 2
    parts = (box(handle, (x0 + handle[0] / 2, 0.0)), box(head, (x0 + handle[0] + head[0] / 2, 0.0)))
    positives = (along_x(x0 + 0.25 * handle[0], x0 + 0.85 * handle[0]),)
    head_x = x0 + handle[0] + head[0] / 2
    negatives = (GraspSite((head_x, 0.0), (head_x, 0.0), math.pi / 2, forbidden=True), across_x(x0 + handle[0] / 2))
    return Draft(kind, category, parts, rgb, density, positives, negatives)


@generator("screwdriver")
def _screwdriver(rng: np.random.Generator) -> Draft:
    r_handle, l_handle = _u(rng, 0.010, 0.017), _u(rng, 0.07, 0.11)
    r_shaft, l_shaft = _u(rng, 0.0055, 0.0075), _u(rng, 0.06, 0.13)
    ferrule = rng.random() < 0.6
    r_ferrule, l_ferrule = (_u(rng, r_shaft + 0.001, r_handle - 0.001), _u(rng, 0.01, 0.02)) if ferrule else (0.0, 0.0)
    total = l_handle + l_ferrule + l_shaft
    x0 = -total / 2
    parts: list[PartSpec] = [lying(r_handle, l_handle, x0 + l_handle / 2)]
    if ferrule:
        parts.append(lying(r_ferrule, l_ferrule, x0 + l_handle + l_ferrule / 2))
    shaft_x0 = x0 + l_handle + l_ferrule
    parts.append(lying(r_shaft, l_shaft, shaft_x0 + l_shaft / 2))
    positives = (along_x(x0 + 0.2 * l_handle, x0 + 0.8 * l_handle),)
    negatives = (
        GraspSite((shaft_x0 + 0.5 * l_shaft, 0.0), (shaft_x0 + 0.9 * l_shaft, 0.0), math.pi / 2, forbidden=True),
        across_x(x0 + l_handle / 2),
    )
    return Draft("screwdriver", "screwdriver", tuple(parts), colour(rng), 900.0, positives, negatives)


@generator("knife")
def _knife(rng: np.random.Generator) -> Draft:
    handle = (_u(rng, 0.08, 0.12), _u(rng, 0.015, 0.024), _u(rng, 0.012, 0.02))
    blade = (_u(rng, 0.08, 0.12), _u(rng, 0.015, 0.035), _u(rng, 0.006, 0.007))
    return _handle_tool(handle, blade, rng, "knife", "knife", colour(rng, value=(0.1, 0.7)), 1500.0)


@generator("fork")
def _fork(rng: np.random.Generator) -> Draft:
    handle = (_u(rng, 0.1, 0.13), _u(rng, 0.01, 0.016), _u(rng, 0.006, 0.009))
    head = (_u(rng, 0.02, 0.03), _u(rng, 0.022, 0.03), 0.006)
    draft = _handle_tool(handle, head, rng, "fork", "fork", grey(rng), 3000.0)
    prongs = int(rng.integers(3, 5))
    prong_width, prong_length = 0.0055, _u(rng, 0.03, 0.045)
    x_head_end = draft.parts[1].pos[0] + head[0] / 2
    spread = head[1] - prong_width
    extra = tuple(
        box((prong_length, prong_width, 0.006), (x_head_end + prong_length / 2, -spread / 2 + spread * k / (prongs - 1)))
        for k in range(prongs)
    )
    parts = _recentre(draft.parts + extra)
    shift = parts[0].pos[0] - draft.parts[0].pos[0]
    return Draft(
        "fork",
        "fork",
        parts,
        draft.rgb,
        draft.density_kg_m3,
        _shift_sites(draft.positives, shift),
        _shift_sites(draft.negatives, shift)
        + (
            GraspSite(
                (x_head_end + prong_length / 2 + shift, 0.0), (x_head_end + prong_length / 2 + shift, 0.0), math.pi / 2, forbidden=True
            ),
        ),
    )


@generator("spoon")
def _spoon(rng: np.random.Generator) -> Draft:
    l_handle, w_handle = _u(rng, 0.1, 0.14), _u(rng, 0.01, 0.016)
    r_bowl, t_bowl = _u(rng, 0.015, 0.024), _u(rng, 0.006, 0.01)
    stretch = _u(rng, 0.0, 0.012)
    x0 = -(l_handle + 2 * r_bowl + stretch) / 2
    x_bowl = x0 + l_handle + r_bowl
    t_handle = _u(rng, 0.006, 0.009)
    parts = (
        box((l_handle, w_handle, t_handle), (x0 + l_handle / 2, 0.0)),
        upright(r_bowl, t_bowl, (x_bowl, 0.0)),
        upright(r_bowl, t_bowl, (x_bowl + stretch, 0.0)),
    )
    positives = (along_x(x0 + 0.35 * l_handle, x0 + 0.9 * l_handle),)
    negatives = (
        GraspSite((x_bowl + stretch / 2, 0.0), (x_bowl + stretch / 2, 0.0), math.pi / 2, forbidden=True),
        across_x(x0 + l_handle / 2),
    )
    return Draft("spoon", "spoon", parts, grey(rng) if rng.random() < 0.6 else colour(rng), 2500.0, positives, negatives)


@generator("spatula")
def _spatula(rng: np.random.Generator) -> Draft:
    handle = (_u(rng, 0.12, 0.16), _u(rng, 0.016, 0.025), _u(rng, 0.01, 0.016))
    head = (_u(rng, 0.06, 0.085), _u(rng, 0.05, 0.08), _u(rng, 0.006, 0.01))
    wood = rng.random() < 0.5
    rgb = colour(rng, hue=(0.06, 0.11), saturation=(0.4, 0.6), value=(0.55, 0.8)) if wood else colour(rng)
    return _handle_tool(handle, head, rng, "spatula", "spatula", rgb, 700.0)


@generator("brush")
def _brush(rng: np.random.Generator) -> Draft:
    handle = (_u(rng, 0.08, 0.13), _u(rng, 0.022, 0.032), _u(rng, 0.014, 0.022))
    head = (_u(rng, 0.07, 0.1), _u(rng, 0.045, 0.075), _u(rng, 0.012, 0.018))
    draft = _handle_tool(handle, head, rng, "brush", "brush", colour(rng), 500.0)
    head_part = draft.parts[1]
    bristles = box(
        (head[0] - _u(rng, 0.005, 0.015), head[1] - _u(rng, 0.004, 0.01), _u(rng, 0.008, 0.016)), (head_part.pos[0], 0.0), head[2]
    )
    return Draft("brush", "brush", draft.parts + (bristles,), draft.rgb, draft.density_kg_m3, draft.positives, draft.negatives)


@generator("hammer")
def _hammer(rng: np.random.Generator) -> Draft:
    l_handle, w_handle, t_handle = _u(rng, 0.14, 0.19), _u(rng, 0.018, 0.028), _u(rng, 0.015, 0.022)
    head = (_u(rng, 0.02, 0.03), _u(rng, 0.07, 0.09), _u(rng, 0.022, 0.03))
    x0 = -(l_handle + head[0]) / 2
    x_head = x0 + l_handle + head[0] / 2
    parts = (box((l_handle, w_handle, t_handle), (x0 + l_handle / 2, 0.0)), box(head, (x_head, 0.0)))
    positives = (along_x(x_head - head[0] / 2 - 0.07, x_head - head[0] / 2 - 0.025),)
    negatives = (GraspSite((x0 + 0.02, 0.0), (x0 + 0.04, 0.0), math.pi / 2, forbidden=True), GraspSite((x_head, 0.0), (x_head, 0.0), 0.0))
    return Draft("hammer", "hammer", parts, colour(rng, value=(0.25, 0.8)), 1500.0, positives, negatives)


@generator("scissors")
def _scissors(rng: np.random.Generator) -> Draft:
    l_blade, w_blade = _u(rng, 0.07, 0.12), _u(rng, 0.008, 0.012)
    r_ring, t_ring = _u(rng, 0.012, 0.022), _u(rng, 0.008, 0.012)
    y_ring = r_ring + _u(rng, 0.0, 0.004)
    x_ring = -r_ring - _u(rng, 0.0, 0.01)
    parts: tuple[PartSpec, ...] = (
        box((l_blade, w_blade, 0.006), (l_blade / 2, w_blade / 2)),
        box((l_blade, w_blade, 0.006), (l_blade / 2, -w_blade / 2)),
        upright(r_ring, t_ring, (x_ring, y_ring)),
        upright(r_ring, t_ring, (x_ring, -y_ring)),
    )
    parts = _recentre(parts)
    shift = parts[0].pos[0] - l_blade / 2
    positives = (
        round_site(x_ring + shift, y_ring),
        round_site(x_ring + shift, -y_ring),
        GraspSite((x_ring + shift, 0.0), (x_ring + shift, 0.0), math.pi / 2),
    )
    negatives = (GraspSite((0.6 * l_blade + shift, 0.0), (0.9 * l_blade + shift, 0.0), math.pi / 2, forbidden=True),)
    return Draft("scissors", "scissors", parts, colour(rng), 2000.0, positives, negatives)


# ---------------------------------------------------------------------- long, narrow things
@generator("marker")
def _marker(rng: np.random.Generator) -> Draft:
    r, length = _u(rng, 0.0075, 0.012), _u(rng, 0.09, 0.13)
    r_cap, l_cap = r + _u(rng, 0.0005, 0.002), _u(rng, 0.03, 0.05)
    x0 = -(length + l_cap) / 2
    parts = (
        CylinderPart(pos=(x0 + length / 2, 0.0, r_cap), radius=r, height=length, axis="x"),
        lying(r_cap, l_cap, x0 + length + l_cap / 2),
    )
    return Draft(
        "marker",
        "marker",
        parts,
        colour(rng, value=(0.05, 0.9)),
        700.0,
        (along_x(x0 + 0.2 * length, x0 + 0.9 * length),),
        (across_x(x0 + length / 2),),
    )


@generator("pen")
def _pen(rng: np.random.Generator) -> Draft:
    r, length = _u(rng, 0.0055, 0.0068), _u(rng, 0.12, 0.15)
    clip = (_u(rng, 0.03, 0.045), 0.0055, 0.0055)
    x0 = -length / 2
    parts = (lying(r, length, 0.0), box(clip, (x0 + 0.015 + clip[0] / 2, 0.0), 2 * r - 0.002))
    return Draft("pen", "pen", parts, colour(rng, value=(0.1, 0.9)), 900.0, (along_x(-0.3 * length, 0.3 * length),), (across_x(0.0),))


@generator("remote")
def _remote(rng: np.random.Generator) -> Draft:
    length, width, thick = _u(rng, 0.14, 0.21), _u(rng, 0.038, 0.058), _u(rng, 0.015, 0.026)
    parts: list[PartSpec] = [box((length, width, thick))]
    for _ in range(int(rng.integers(1, 4))):
        parts.append(box((_u(rng, 0.01, 0.04), _u(rng, 0.01, width - 0.01), 0.006), (_u(rng, -0.3, 0.3) * length, 0.0), thick))
    return Draft(
        "remote",
        "remote",
        tuple(parts),
        colour(rng, saturation=(0.0, 0.3), value=(0.1, 0.5)),
        800.0,
        (along_x(-0.3 * length, 0.3 * length),),
        (across_x(0.0),),
    )


# ---------------------------------------------------------------------- boxes and blocks
@generator("box")
def _box(rng: np.random.Generator) -> Draft:
    kind = rng.choice(["long", "standing", "flat"])
    if kind == "long":
        size = (_u(rng, 0.1, 0.2), _u(rng, 0.03, 0.07), _u(rng, 0.02, 0.06))
    elif kind == "standing":
        size = (_u(rng, 0.05, 0.07), _u(rng, 0.03, 0.05), _u(rng, 0.08, 0.15))
    else:
        size = (_u(rng, 0.09, 0.15), _u(rng, 0.045, 0.07), _u(rng, 0.015, 0.035))
    return Draft(
        f"{kind}_box",
        "box",
        (box(size),),
        colour(rng, saturation=(0.1, 0.8)),
        400.0,
        (along_x(-0.3 * size[0] + 0.01, 0.3 * size[0] - 0.01),),
        (across_x(0.0),),
    )


@generator("case")
def _case(rng: np.random.Generator) -> Draft:
    """A glasses case: a flat box with a lid, written as a ``box`` (``case`` has no templates)."""
    length, width, h = _u(rng, 0.13, 0.17), _u(rng, 0.045, 0.07), _u(rng, 0.018, 0.03)
    lid = (length - _u(rng, 0.005, 0.015), width - _u(rng, 0.004, 0.01), _u(rng, 0.01, 0.02))
    parts = (box((length, width, h)), box(lid, bottom_z=h))
    return Draft(
        "glasses_case", "box", parts, colour(rng, value=(0.15, 0.7)), 300.0, (along_x(-0.3 * length, 0.3 * length),), (across_x(0.0),)
    )


@generator("sponge")
def _sponge(rng: np.random.Generator) -> Draft:
    length, width, h = _u(rng, 0.08, 0.12), _u(rng, 0.05, 0.072), _u(rng, 0.02, 0.04)
    parts: tuple[PartSpec, ...] = (box((length, width, h)),)
    if rng.random() < 0.6:
        parts += (box((length, width, _u(rng, 0.006, 0.01)), bottom_z=h),)
    return Draft(
        "sponge",
        "sponge",
        parts,
        colour(rng, saturation=(0.5, 0.9), value=(0.6, 0.95)),
        60.0,
        (along_x(-0.25 * length, 0.25 * length),),
        (across_x(0.0),),
    )


@generator("block")
def _block(rng: np.random.Generator) -> Draft:
    a, b, c = _u(rng, 0.02, 0.065), _u(rng, 0.02, 0.065), _u(rng, 0.02, 0.07)
    if rng.random() < 0.4:
        b = c = a
    sites = (GraspSite((0.0, 0.0), (0.0, 0.0), 0.0), GraspSite((0.0, 0.0), (0.0, 0.0), math.pi / 2))
    return Draft("cube" if a == b == c else "block", "block", (box((a, b, c)),), colour(rng), 600.0, sites, ())


@generator("tape")
def _tape(rng: np.random.Generator) -> Draft:
    r, h = _u(rng, 0.024, 0.037), _u(rng, 0.012, 0.05)
    return Draft(
        "tape", "tape", (upright(r, h),), colour(rng, saturation=(0.1, 0.7), value=(0.5, 0.95)), 700.0, (round_site(),), (_edge(r),)
    )


@generator("ball")
def _ball(rng: np.random.Generator) -> Draft:
    r = _u(rng, 0.02, 0.037)
    return Draft("ball", "ball", (ball(r),), colour(rng, value=(0.5, 0.98)), 200.0, (round_site(),), (_edge(r),))


# ---------------------------------------------------------------------- fruit and toys
@generator("fruit")
def _fruit(rng: np.random.Generator) -> Draft:
    kind = str(rng.choice(["apple", "orange", "lemon", "banana", "pear", "tomato"]))
    stem = 0.0055
    if kind in ("apple", "orange", "tomato"):
        r = _u(rng, 0.028, 0.037) if kind != "tomato" else _u(rng, 0.022, 0.035)
        hue = {"apple": (-0.02, 0.3), "orange": (0.06, 0.1), "tomato": (-0.02, 0.02)}[kind]
        parts: tuple[PartSpec, ...] = (ball(r),)
        if kind != "orange":
            parts += (upright(stem, _u(rng, 0.006, 0.014), bottom_z=2 * r - 0.004),)
        return Draft(kind, kind, parts, colour(rng, hue=hue, saturation=(0.7, 1.0), value=(0.5, 0.95)), 850.0, (round_site(),), (_edge(r),))
    if kind == "lemon":
        r, d = _u(rng, 0.022, 0.03), _u(rng, 0.004, 0.012)
        tip = _u(rng, 0.0055, 0.008)
        parts = (
            ball(r, (-d, 0.0)),
            ball(r, (d, 0.0)),
            ball(tip, (-d - r + tip / 2, 0.0), r - tip),
            ball(tip, (d + r - tip / 2, 0.0), r - tip),
        )
        return Draft(
            "lemon",
            "lemon",
            parts,
            colour(rng, hue=(0.13, 0.17), saturation=(0.7, 1.0), value=(0.8, 1.0)),
            900.0,
            (GraspSite((-d / 2, 0.0), (d / 2, 0.0), math.pi / 2),),
            (across_x(0.0),),
        )
    if kind == "banana":
        r, segment, bend = _u(rng, 0.015, 0.02), _u(rng, 0.04, 0.05), _u(rng, 0.01, 0.025)
        xs = [(k - 1.5) * 0.85 * segment for k in range(4)]
        ys = [bend * (x / xs[-1]) ** 2 - bend / 2 for x in xs]
        parts = tuple(lying(r, segment, x, y) for x, y in zip(xs, ys))
        parts += (CylinderPart(pos=(xs[-1] + segment / 2 + 0.01, ys[-1] + 0.003, r), radius=stem, height=0.02, axis="x"),)
        return Draft(
            "banana",
            "banana",
            parts,
            colour(rng, hue=(0.12, 0.15), saturation=(0.6, 0.9), value=(0.75, 0.98)),
            900.0,
            (GraspSite((xs[1], ys[1]), (xs[2], ys[2]), math.pi / 2),),
            (across_x(0.0, ys[1]),),
        )
    r_body, r_top = _u(rng, 0.027, 0.036), _u(rng, 0.017, 0.023)
    parts = (
        ball(r_body),
        ball(r_top, (_u(rng, -0.004, 0.004), 0.0), 2 * r_body - r_top * 1.2),
        upright(stem, _u(rng, 0.008, 0.015), bottom_z=2 * r_body + r_top * 0.7),
    )
    return Draft(
        "pear",
        "pear",
        parts,
        colour(rng, hue=(0.15, 0.25), saturation=(0.5, 0.9), value=(0.6, 0.9)),
        900.0,
        (round_site(),),
        (_edge(r_body),),
    )


@generator("toy")
def _toy(rng: np.random.Generator) -> Draft:
    kind = str(rng.choice(["car", "duck", "figure"]))
    if kind == "car":
        length, width, h = _u(rng, 0.07, 0.12), _u(rng, 0.035, 0.055), _u(rng, 0.018, 0.03)
        r_wheel = _u(rng, 0.008, 0.013)
        axle = width + _u(rng, 0.004, 0.01)
        body_bottom = r_wheel * 0.6
        parts: tuple[PartSpec, ...] = (
            box((length, width, h), bottom_z=body_bottom),
            box(
                (length * _u(rng, 0.4, 0.6), width * _u(rng, 0.8, 0.95), _u(rng, 0.012, 0.022)), (-_u(rng, 0.0, 0.01), 0.0), body_bottom + h
            ),
            lying(r_wheel, axle, 0.32 * length, axis="y"),
            lying(r_wheel, axle, -0.32 * length, axis="y"),
        )
        return Draft("toy_car", "toy_car", parts, colour(rng), 500.0, (along_x(-0.2 * length, 0.2 * length),), (across_x(0.0),))
    if kind == "duck":
        r_body, r_head = _u(rng, 0.024, 0.034), _u(rng, 0.015, 0.022)
        x_head = _u(rng, 0.012, 0.022)
        parts = (
            ball(r_body),
            ball(r_head, (x_head, 0.0), 2 * r_body - r_head * 0.9),
            box((_u(rng, 0.012, 0.018), _u(rng, 0.01, 0.014), 0.007), (x_head + r_head, 0.0), 2 * r_body - r_head * 0.9 + r_head - 0.004),
        )
        return Draft("duck", "toy", parts, colour(rng, saturation=(0.6, 1.0), value=(0.6, 1.0)), 300.0, (round_site(),), (_edge(r_body),))
    torso = (_u(rng, 0.04, 0.06), _u(rng, 0.025, 0.035), _u(rng, 0.015, 0.025))
    head = _u(rng, 0.018, 0.026)
    legs = (_u(rng, 0.04, 0.06), _u(rng, 0.009, 0.012), torso[2] * 0.8)
    parts = (
        box(torso),
        box((head, head, head), (torso[0] / 2 + head / 2, 0.0)),
        box(legs, (-torso[0] / 2 - legs[0] / 2, legs[1])),
        box(legs, (-torso[0] / 2 - legs[0] / 2, -legs[1])),
    )
    parts = _recentre(parts)
    x_torso = parts[0].pos[0]
    return Draft(
        "figure",
        "action_figure",
        parts,
        colour(rng),
        600.0,
        (along_x(x_torso - 0.2 * torso[0], x_torso + 0.2 * torso[0]),),
        (across_x(x_torso),),
    )


# ---------------------------------------------------------------------- helpers
def _footprint_centre_x(parts: tuple[PartSpec, ...]) -> float:
    lows = [p.pos[0] - p.half_extents_m()[0] for p in parts]
    highs = [p.pos[0] + p.half_extents_m()[0] for p in parts]
    return (min(lows) + max(highs)) / 2


def _moved(part: PartSpec, dx: float) -> PartSpec:
    return dataclasses.replace(part, pos=(part.pos[0] + dx, part.pos[1], part.pos[2]))


def _recentre(parts: tuple[PartSpec, ...]) -> tuple[PartSpec, ...]:
    """The parts moved along x so the footprint is centred on the origin."""
    dx = -_footprint_centre_x(parts)
    return tuple(_moved(p, dx) for p in parts)


def _shift_sites(sites: tuple[GraspSite, ...], dx: float) -> tuple[GraspSite, ...]:
    return tuple(
        GraspSite((s.start_xy_m[0] + dx, s.start_xy_m[1]), (s.end_xy_m[0] + dx, s.end_xy_m[1]), s.closing_yaw_rad, s.any_yaw, s.forbidden)
        for s in sites
    )


def families() -> list[str]:
    """Every family with a generator, sorted."""
    return sorted(GENERATORS)


def make_object(family: str, name: str, rng: np.random.Generator) -> SimObject:
    """Draw one object of ``family`` (no held-out check: see :mod:`rtgrasp_robot.dataset.sim_held_out`).

    Args:
        family: One of :func:`families`.
        name: Its unique name (lowercase letters, digits and ``_``).
        rng: The generator to draw from.

    Draws that do not fit a :data:`MAX_FOOTPRINT_M` square at every yaw are drawn again.

    Raises:
        KeyError: Unknown family.
    """
    for _ in range(MAX_FOOTPRINT_DRAWS):
        draft = GENERATORS[family](rng)
        if footprint_radius_m(draft.parts) <= MAX_FOOTPRINT_M / 2:
            break
    else:
        raise RuntimeError(f"the {family} generator drew nothing that fits a {MAX_FOOTPRINT_M} m square")
    volume_m3 = sum(part_volume_m3(p) for p in draft.parts)
    spec = ObjectSpec(
        name=name,
        category=draft.category,
        mass_kg=float(np.clip(volume_m3 * draft.density_kg_m3, 0.005, 2.0)),
        rgba=(round(draft.rgb[0], 3), round(draft.rgb[1], 3), round(draft.rgb[2], 3), draft.alpha),
        shape=draft.parts,
        placements=(),
    )
    return SimObject(spec, family, draft.kind, draft.positives, draft.negatives)
