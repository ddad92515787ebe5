#!/usr/bin/env python3
"""Render a benchmark scene with Mitsuba 3 and a Whitted integrator, and
count its rays, for benches/peers.sh.

    python3 benches/mitsuba_whitted.py SCENE.json [--threads 2] [--repeat 3] [--out OUT.png]

SCENE.json is written by `examples/bench_scenes.rs` beside the RON and
POV-Ray twins. Prints one line: `mitsuba SECONDS RAYS`, the fastest render
of the repeats (each after a first render that compiles the kernels) and
the rays that render traced (camera, shadow and secondary rays, each
intersection or occlusion query counted once).

The integrator follows rtx's shading model: ambient times the diffuse
colour, Phong diffuse and highlight per light without distance falloff,
one shadow ray to a point light or N to points on a soft light's disc,
mirrors and glass followed up to the scene's depth. Two differences, both
leaving Mitsuba fewer rays: at glass it follows one branch per ray
(reflection or refraction, picked by the Fresnel weight) where rtx follows
both; it has no early exit for soft shadows (compare with the `_noexit`
scene). The hyperboloid is a 512 x 128 triangle mesh with two discs, as
Mitsuba has no hyperboloid. Needs `pip install mitsuba numpy` and an
LLVM library (Debian: `apt-get install libllvm19`, then
DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so).
"""
import argparse
import json
import math
import sys
import time

import drjit as dr
import mitsuba as mi
import numpy as np

VARIANT = "llvm_ad_rgb"


def rgb(value):
    return {"type": "rgb", "value": [float(x) for x in value]}


def bsdf_of(material):
    """Glass and mirrors are Mitsuba's delta BSDFs; everything else is
    diffuse (its colour is what the integrator's ambient and Phong terms
    scale). Phong highlights come from the integrator's own table."""
    if material["refractive_index"] is not None:
        return {"type": "dielectric", "int_ior": material["refractive_index"], "ext_ior": 1.0}
    if material["reflect"] > 0.0:
        if material["diffuse"] > 0.0:
            sys.exit("a material both diffuse and mirror is not in the twin's model")
        return {"type": "conductor", "material": "none",
                "specular_reflectance": rgb([material["reflect"]] * 3)}
    kd = material["diffuse"]
    if material["checker"] is not None:
        first, second = material["checker"]
        # The plane's rectangle spans 400 units and its uv [0, 1]; one uv unit
        # of Mitsuba's checkerboard holds two squares, so 200 per uv unit
        # gives squares of one scene unit.
        reflectance = {"type": "checkerboard",
                       "color0": rgb([kd * c for c in first]),
                       "color1": rgb([kd * c for c in second]),
                       "to_uv": mi.ScalarTransform4f().scale([200.0, 200.0, 1.0])}
    else:
        reflectance = rgb([kd * c for c in material["color"]])
    return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": reflectance}}


def any_perpendicular(v):
    a = np.array([1.0, 0.0, 0.0]) if abs(v[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    p = np.cross(v, a)
    return p / np.linalg.norm(p)


def plane_shape(obj, bsdf):
    """A 400 x 400 rectangle standing in for the infinite plane."""
    point = np.array(obj["point"], dtype=float)
    normal = np.array(obj["normal"], dtype=float)
    to_world = mi.ScalarTransform4f().look_at(
        origin=point.tolist(), target=(point + normal).tolist(),
        up=any_perpendicular(normal).tolist()) @ mi.ScalarTransform4f().scale([200.0, 200.0, 1.0])
    return {"type": "rectangle", "to_world": to_world, "bsdf": bsdf}


def hyperboloid_shapes(obj, bsdf, mesh_bsdf, around=512, along=128):
    """x^2 + z^2 - y^2 = waist^2 for |y| <= half_height as a triangle mesh
    with smooth normals, closed by a disc at each end."""
    waist, half = obj["waist"], obj["half_height"]
    cx, cy, cz = obj["center"]
    ys = np.linspace(-half, half, along + 1)
    angles = np.linspace(0.0, 2.0 * np.pi, around, endpoint=False)
    y, angle = np.meshgrid(ys, angles, indexing="ij")
    radius = np.sqrt(waist * waist + y * y)
    x, z = radius * np.cos(angle), radius * np.sin(angle)
    positions = np.stack([x + cx, y + cy, z + cz], axis=-1).reshape(-1, 3)
    normals = np.stack([x, -y, z], axis=-1).reshape(-1, 3)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    row, column = np.meshgrid(np.arange(along), np.arange(around), indexing="ij")
    nxt = (column + 1) % around
    a, b = row * around + column, row * around + nxt
    c, d = (row + 1) * around + column, (row + 1) * around + nxt
    faces = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3),
                            np.stack([b, c, d], -1).reshape(-1, 3)])
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(mesh_bsdf)
    mesh = mi.Mesh("hyperboloid", len(positions), len(faces), props, has_vertex_normals=True)
    params = mi.traverse(mesh)
    params["vertex_positions"] = type(params["vertex_positions"])(positions.astype(np.float32).ravel())
    params["vertex_normals"] = type(params["vertex_normals"])(normals.astype(np.float32).ravel())
    params["faces"] = type(params["faces"])(faces.astype(np.uint32).ravel())
    params.update()
    cap_radius = math.sqrt(waist * waist + half * half)
    shapes = {"hyperboloid": mesh}
    for name, sign in (("top", 1.0), ("bottom", -1.0)):
        center = [cx, cy + sign * half, cz]
        shapes["hyperboloid_" + name] = {
            "type": "disk", "bsdf": bsdf,
            "to_world": mi.ScalarTransform4f().translate(center)
            .rotate([1.0, 0.0, 0.0], -90.0 * sign).scale([cap_radius, cap_radius, 1.0])}
    return shapes


def make_integrator_class():
    class Whitted(mi.SamplingIntegrator):
        def __init__(self, props):
            mi.SamplingIntegrator.__init__(self, props)
            self.rays = dr.zeros(mi.UInt64, 1)

        def configure(self, description, scene):
            self.depth = description["reflection_depth"]
            self.ambient = description["ambient"]
            self.background = mi.Color3f(*description["background"])
            self.lights = description["lights"]
            # Phong highlight strength and exponent per shape, indexed by the
            # shape's id in Mitsuba's registry (what si.shape reinterprets to).
            ids, strengths, exponents = [0], [0.0], [1.0]
            # Mitsuba may merge shapes that share a BSDF into one, so the
            # material comes from the shape's BSDF, whose id is its name.
            for shape in scene.shapes():
                material = description["materials"][shape.bsdf().id()]
                ids.append(int(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(shape))[0]))
                strengths.append(material["specular"])
                exponents.append(material["shininess"])
            size = max(ids) + 1
            strength, exponent = np.zeros(size, np.float32), np.ones(size, np.float32)
            strength[ids], exponent[ids] = strengths, exponents
            self.strength, self.exponent, self.table_size = mi.Float(strength), mi.Float(exponent), size

        @dr.syntax
        def sample(self, scene, sampler, primary, medium=None, active=True):
            ray = mi.Ray3f(primary)
            radiance = mi.Color3f(0.0)
            throughput = mi.Color3f(1.0)
            bounces = mi.UInt32(0)
            rays = mi.UInt32(0)
            going = mi.Bool(active)
            valid = mi.Bool(False)
            while going:
                si = scene.ray_intersect(ray, going)
                rays += 1
                hit = si.is_valid()
                valid |= hit & (bounces == 0)
                radiance += dr.select(hit, 0.0, throughput * self.background)
                bsdf = si.bsdf(ray)
                delta = mi.has_flag(bsdf.flags(), mi.BSDFFlags.Delta)
                shaded = hit & ~delta
                albedo = bsdf.eval_diffuse_reflectance(si, shaded)
                radiance += dr.select(shaded, throughput * self.ambient * albedo, 0.0)
                shape = dr.reinterpret_array(mi.UInt32, si.shape)
                in_table = shaded & (shape < self.table_size)
                strength = dr.gather(mi.Float, self.strength, shape, in_table)
                exponent = dr.select(in_table, dr.gather(mi.Float, self.exponent, shape, in_table), 1.0)
                to_viewer = -ray.d
                normal = dr.select(dr.dot(si.n, to_viewer) < 0.0, -si.n, si.n)
                for light in self.lights:
                    centre = mi.Point3f(*light["position"])
                    to_light = dr.normalize(centre - si.p)
                    cos_light = dr.dot(normal, to_light)
                    lit = shaded & (cos_light > 0.0)
                    disc_u, disc_v = mi.coordinate_system(to_light)
                    count = light["shadow_rays"]
                    seen = mi.Float(0.0)
                    ray_index = mi.UInt32(0)
                    while lit & (ray_index < count):
                        target = mi.Point3f(centre)
                        if light["radius"] > 0.0:
                            offset = mi.warp.square_to_uniform_disk_concentric(sampler.next_2d(lit))
                            target = centre + light["radius"] * (disc_u * offset.x + disc_v * offset.y)
                        blocked = scene.ray_test(si.spawn_ray_to(target), lit)
                        seen += dr.select(blocked, 0.0, 1.0)
                        rays += 1
                        ray_index += 1
                    mirrored = 2.0 * cos_light * normal - to_light
                    highlight = strength * dr.power(dr.maximum(dr.dot(mirrored, to_viewer), 0.0), exponent)
                    local = (albedo + highlight) * cos_light * (seen / count)
                    radiance += dr.select(lit, throughput * local, 0.0)
                follow = hit & delta & (bounces < self.depth)
                context = mi.BSDFContext()
                bs, weight = bsdf.sample(context, si, sampler.next_1d(follow), sampler.next_2d(follow), follow)
                throughput *= dr.select(follow, weight, 1.0)
                ray = si.spawn_ray(si.to_world(bs.wo))
                bounces += 1
                going = follow & (dr.max(throughput) > 0.0)
            dr.scatter_reduce(dr.ReduceOp.Add, self.rays, mi.UInt64(rays), mi.UInt32(0), active)
            return radiance, valid, []

        def aov_names(self):
            return []

        def to_string(self):
            return "Whitted"

    return Whitted



def build_scene(description):
    camera = description["camera"]
    spp = description["spp"]
    scene = {
        "type": "scene",
        "integrator": {"type": "rtx_whitted"},
        "sensor": {
            "type": "perspective", "fov": camera["horizontal_fov"], "fov_axis": "x",
            "near_clip": 1e-3, "far_clip": 1e5,
            "to_world": mi.ScalarTransform4f().look_at(
                origin=camera["eye"], target=camera["look_at"], up=[0.0, 1.0, 0.0]),
            "film": {"type": "hdrfilm", "width": description["width"], "height": description["height"],
                     "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "stratified", "sample_count": spp, "jitter": spp > 1},
        },
    }
    materials = description["materials"]
    for name, material in materials.items():
        scene["bsdf_" + name] = dict(bsdf_of(material), id=name)
    for index, obj in enumerate(description["objects"]):
        bsdf = {"type": "ref", "id": obj["material"]}
        name = "object_%d" % index
        if obj["type"] == "plane":
            shapes = {name: plane_shape(obj, bsdf)}
        elif obj["type"] == "sphere":
            shapes = {name: {"type": "sphere", "center": obj["center"], "radius": obj["radius"], "bsdf": bsdf}}
        elif obj["type"] == "capped_hyperboloid":
            mesh_bsdf = dict(bsdf_of(materials[obj["material"]]), id=obj["material"])
            parts = hyperboloid_shapes(obj, bsdf, mesh_bsdf)
            shapes = {name + "_" + key: shape for key, shape in parts.items()}
        else:
            sys.exit("unknown object type %r" % obj["type"])
        scene.update(shapes)
    return scene


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out")
    arguments = parser.parse_args()
    if arguments.repeat < 1:
        parser.error("--repeat must be at least 1 (a first render compiles the kernels and is not timed)")
    with open(arguments.scene) as file:
        description = json.load(file)
    mi.set_variant(VARIANT)
    dr.set_thread_count(arguments.threads)
    mi.register_integrator("rtx_whitted", lambda props: make_integrator_class()(props))
    scene = mi.load_dict(build_scene(description))
    integrator = scene.integrator()
    integrator.configure(description, scene)
    best = None
    for repeat in range(arguments.repeat + 1):
        integrator.rays = dr.zeros(mi.UInt64, 1)
        dr.eval(integrator.rays)
        started = time.perf_counter()
        image = mi.render(scene, spp=description["spp"], seed=repeat)
        dr.eval(image)
        dr.sync_thread()
        seconds = time.perf_counter() - started
        rays = int(integrator.rays[0])
        # The first render compiles the kernels: not counted.
        if repeat > 0 and (best is None or seconds < best[0]):
            best = (seconds, rays)
    if arguments.out:
        mi.Bitmap(image).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True).write(
            arguments.out)
    print("mitsuba %.3f %d" % best)


if __name__ == "__main__":
    main()
