"""Loads a fluid_in_video export folder (pipeline.launch export_dir:=, docs/export.md) into Blender
as an animated scene, and optionally renders frames of it headless.

  blender -b --python-exit-code 2 --python scripts/blender_import_fiv.py -- --dir EXPORT_DIR
      [--first N] [--last M] [--render OUT_DIR [--render-frames a,b,...] [--samples 16]]
      [--save scene.blend] [--objects visible|holdout]

One Blender frame per exported frame (same numbers). Per frame:
  objects_<f>.ply  -> mesh object "objects_<f>" (grey), its per-vertex velocity as the POINT
                      attribute "velocity" (FLOAT_VECTOR, m/s; Cycles motion blur and geometry
                      nodes read it); shown on its frame only (keyed hide_render/hide_viewport)
  liquid_<f>.ply   -> mesh object "liquid_<f>" (water-like glass)
  liquid_<f>.vdb   -> volume object "liquid_vdb_<f>" (the level set "surface"; not rendered:
                      the PLY is the surface to render, the VDB is there for volume work)
  smoke_<f>.vdb    -> volume object "smoke_<f>" (Principled Volume on the "density" grid)
  camera_<f>.json  -> the camera "fiv_camera": focal length and lens shift from K, resolution
                      from the image size, pose keyed per frame (optical frame x right, y down,
                      z forward -> Blender's camera looking down its -z with +y up)
  image_<f>.png    -> the backplate: an image sequence behind the render (compositor), and the
                      camera's viewport background
Everything is in the export's world frame (fiv_world: z up, metres), as Blender expects.
Prints one line per kind with what was loaded; exits with status 1 when a file does not load or
an imported mesh does not have the PLY's vertex and face counts and velocities.
"""
import argparse
import json
import os
import struct
import sys

import bpy
import numpy as np
from mathutils import Matrix

PLY_TYPES = {'char': 'i1', 'int8': 'i1', 'uchar': 'u1', 'uint8': 'u1', 'short': 'i2', 'int16': 'i2',
             'ushort': 'u2', 'uint16': 'u2', 'int': 'i4', 'int32': 'i4', 'uint': 'u4', 'uint32': 'u4',
             'float': 'f4', 'float32': 'f4', 'double': 'f8', 'float64': 'f8'}


def read_ply(path):
    """Vertices (N,3), velocities (N,3) or None, triangles (M,3) of a PLY as writePly writes it
    (binary little endian or ascii; vertex properties of any scalar type, faces of 3 indices)."""
    with open(path, 'rb') as f:
        if f.readline().strip() != b'ply':
            raise ValueError('%s: not a PLY file' % path)
        fmt, elements = None, []
        while True:
            line = f.readline().decode('ascii').strip()
            if not line:
                raise ValueError('%s: header ends early' % path)
            words = line.split()
            if words[0] == 'format':
                fmt = words[1]
            elif words[0] == 'element':
                elements.append({'name': words[1], 'count': int(words[2]), 'props': []})
            elif words[0] == 'property':
                elements[-1]['props'].append(words[1:])
            elif words[0] == 'end_header':
                break
        data = f.read()
    verts = vels = tris = None
    if fmt == 'ascii':
        tokens = data.split()
        pos = 0
        for el in elements:
            if el['name'] == 'vertex':
                n = len(el['props'])
                arr = np.array(tokens[pos:pos + n * el['count']], dtype=np.float64).reshape(el['count'], n)
                pos += n * el['count']
                names = [p[-1] for p in el['props']]
                verts = arr[:, [names.index(c) for c in 'xyz']]
                if 'vx' in names:
                    vels = arr[:, [names.index(c) for c in ('vx', 'vy', 'vz')]]
            elif el['name'] == 'face':
                tris = np.zeros((el['count'], 3), np.int64)
                for i in range(el['count']):
                    k = int(tokens[pos])
                    if k != 3:
                        raise ValueError('%s: a face of %d vertices' % (path, k))
                    tris[i] = [int(t) for t in tokens[pos + 1:pos + 4]]
                    pos += 1 + k
        return verts, vels, tris
    if fmt != 'binary_little_endian':
        raise ValueError('%s: format %s not read here' % (path, fmt))
    offset = 0
    for el in elements:
        if el['name'] == 'vertex':
            dtype = np.dtype([(p[-1], '<' + PLY_TYPES[p[0]]) for p in el['props']])
            arr = np.frombuffer(data, dtype, el['count'], offset)
            offset += dtype.itemsize * el['count']
            verts = np.stack([arr[c] for c in 'xyz'], 1).astype(np.float64)
            if 'vx' in arr.dtype.names:
                vels = np.stack([arr[c] for c in ('vx', 'vy', 'vz')], 1).astype(np.float64)
        elif el['name'] == 'face':
            count_t, index_t = el['props'][0][1], el['props'][0][2]
            dtype = np.dtype([('n', '<' + PLY_TYPES[count_t]), ('i', '<' + PLY_TYPES[index_t], 3)])
            arr = np.frombuffer(data, dtype, el['count'], offset)
            offset += dtype.itemsize * el['count']
            if el['count'] and not np.all(arr['n'] == 3):
                raise ValueError('%s: faces must be triangles' % path)
            tris = arr['i'].astype(np.int64)
    return verts, vels, tris


def material(name, color, alpha=1.0, transmission=0.0, roughness=0.5, ior=1.45):
    m = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = m.node_tree.nodes.get('Principled BSDF')
    bsdf.inputs['Base Color'].default_value = (*color, 1.0)
    bsdf.inputs['Roughness'].default_value = roughness
    bsdf.inputs['Transmission'].default_value = transmission
    bsdf.inputs['IOR'].default_value = ior
    bsdf.inputs['Alpha'].default_value = alpha
    return m


def volume_material():
    m = bpy.data.materials.get('fiv_smoke') or bpy.data.materials.new('fiv_smoke')
    m.use_nodes = True
    nodes = m.node_tree.nodes
    for n in list(nodes):
        nodes.remove(n)
    out = nodes.new('ShaderNodeOutputMaterial')
    vol = nodes.new('ShaderNodeVolumePrincipled')
    vol.inputs['Density'].default_value = 5.0  # the exported density is an extinction scale; brighten it
    vol.inputs['Density Attribute'].default_value = 'density'
    m.node_tree.links.new(vol.outputs['Volume'], out.inputs['Volume'])
    return m


def show_only_on(obj, frame, render=True):
    """Visible on `frame` only (in the viewport, and in renders unless render=False), by constant
    keys either side."""
    obj.hide_render = True
    for f, hidden in ((frame - 1, True), (frame, False), (frame + 1, True)):
        obj.hide_viewport = hidden
        obj.keyframe_insert('hide_viewport', frame=f)
        if render:
            obj.hide_render = hidden
            obj.keyframe_insert('hide_render', frame=f)
    for fc in obj.animation_data.action.fcurves:
        for k in fc.keyframe_points:
            k.interpolation = 'CONSTANT'


def mesh_object(name, verts, vels, tris, collection, mat):
    me = bpy.data.meshes.new(name)
    n, m = len(verts), len(tris)
    me.vertices.add(n)
    me.vertices.foreach_set('co', verts.astype(np.float32).ravel())
    me.loops.add(3 * m)
    me.loops.foreach_set('vertex_index', tris.astype(np.int32).ravel())
    me.polygons.add(m)
    me.polygons.foreach_set('loop_start', np.arange(0, 3 * m, 3, dtype=np.int32))
    me.polygons.foreach_set('loop_total', np.full(m, 3, np.int32))
    me.update()
    if vels is not None:
        attr = me.attributes.new('velocity', 'FLOAT_VECTOR', 'POINT')
        attr.data.foreach_set('vector', vels.astype(np.float32).ravel())
    me.materials.append(mat)
    for p in me.polygons:
        p.use_smooth = True
    obj = bpy.data.objects.new(name, me)
    collection.objects.link(obj)
    return obj


def volume_object(name, path, collection, mat=None):
    vol = bpy.data.volumes.new(name)
    vol.filepath = path
    if mat is not None:
        vol.materials.append(mat)
    obj = bpy.data.objects.new(name, vol)
    collection.objects.link(obj)
    vol.grids.load()
    return obj


def camera_matrix(world_from_camera):
    """Blender camera matrix_world of an optical-frame pose (flip y and z)."""
    m = np.array(world_from_camera, dtype=np.float64)
    m[:3, :3] = m[:3, :3] @ np.diag([1.0, -1.0, -1.0])
    return Matrix(m.tolist())


def set_camera(cam_obj, cam, scene, frame):
    w, h = cam['image_size']
    K = np.array(cam['K'])
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    data = cam_obj.data
    data.sensor_fit = 'HORIZONTAL'
    data.sensor_width = 36.0
    data.lens = fx * data.sensor_width / w
    data.shift_x = (w / 2.0 - cx) / max(w, h)
    data.shift_y = (cy - h / 2.0) / max(w, h)
    scene.render.resolution_x, scene.render.resolution_y = int(w), int(h)
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x, scene.render.pixel_aspect_y = 1.0, float(fx / fy)
    cam_obj.matrix_world = camera_matrix(cam['world_from_camera'])
    cam_obj.keyframe_insert('location', frame=frame)
    cam_obj.keyframe_insert('rotation_euler', frame=frame)
    data.keyframe_insert('lens', frame=frame)


def backplate(scene, cam_obj, first_image, first, count):
    """The exported images as an image sequence behind the render, and as the viewport background."""
    img = bpy.data.images.load(first_image)
    img.source = 'SEQUENCE'
    scene.render.film_transparent = True
    scene.use_nodes = True
    tree = scene.node_tree
    for n in list(tree.nodes):
        tree.nodes.remove(n)
    layers = tree.nodes.new('CompositorNodeRLayers')
    plate = tree.nodes.new('CompositorNodeImage')
    plate.image = img
    plate.frame_duration = count
    plate.frame_start = first
    plate.frame_offset = first - 1  # image_<first>.png is shown on scene frame `first`
    over = tree.nodes.new('CompositorNodeAlphaOver')
    comp = tree.nodes.new('CompositorNodeComposite')
    tree.links.new(plate.outputs['Image'], over.inputs[1])
    tree.links.new(layers.outputs['Image'], over.inputs[2])
    tree.links.new(over.outputs['Image'], comp.inputs['Image'])
    cam_obj.data.show_background_images = True
    bg = cam_obj.data.background_images.new()
    bg.image = img
    bg.image_user.frame_duration = count
    bg.image_user.frame_start = first
    bg.image_user.frame_offset = first - 1


def main(argv):
    ap = argparse.ArgumentParser(prog='blender_import_fiv.py', description=__doc__.split('\n')[0])
    ap.add_argument('--dir', required=True, help='export folder (scene.json)')
    ap.add_argument('--first', type=int, default=None, help='first frame (default: the first exported)')
    ap.add_argument('--last', type=int, default=None, help='last frame (default: the last exported)')
    ap.add_argument('--render', default='', help='render into this folder (render_<frame>.png)')
    ap.add_argument('--render-frames', default='', help='comma separated frames to render (default: first..last)')
    ap.add_argument('--samples', type=int, default=16, help='Cycles samples per pixel')
    ap.add_argument('--save', default='', help='save the scene as this .blend')
    ap.add_argument('--objects', choices=('visible', 'holdout'), default='visible',
                    help='holdout: the object meshes only hide the fluid behind them (the video shows the objects)')
    a = ap.parse_args(argv)

    manifest = json.load(open(os.path.join(a.dir, 'scene.json')))
    frames = [f for f in manifest['frames']
              if (a.first is None or f['frame'] >= a.first) and (a.last is None or f['frame'] <= a.last)]
    if not frames:
        raise SystemExit('blender_import_fiv: no frames in range')
    first, last = frames[0]['frame'], frames[-1]['frame']
    scene = bpy.context.scene
    for obj in list(bpy.data.objects):  # the factory scene's cube, light and camera
        bpy.data.objects.remove(obj)
    scene.frame_start, scene.frame_end = first, last
    fps = (len(manifest['frames']) - 1) / (manifest['frames'][-1]['stamp'] - manifest['frames'][0]['stamp']) \
        if len(manifest['frames']) > 1 else 15.0
    scene.render.fps = max(1, int(round(fps)))
    col = bpy.data.collections.new('fluid_in_video')
    scene.collection.children.link(col)
    grey = material('fiv_objects', (0.75, 0.75, 0.72), roughness=0.6)
    water = material('fiv_liquid', (0.55, 0.75, 1.0), transmission=1.0, roughness=0.05, ior=1.33)
    smoke = volume_material()
    cam_obj = bpy.data.objects.new('fiv_camera', bpy.data.cameras.new('fiv_camera'))
    col.objects.link(cam_obj)
    scene.camera = cam_obj
    sun = bpy.data.objects.new('fiv_sun', bpy.data.lights.new('fiv_sun', 'SUN'))
    sun.data.energy = 3.0
    sun.rotation_euler = (0.6, 0.2, 0.8)
    col.objects.link(sun)
    scene.world = scene.world or bpy.data.worlds.new('World')
    scene.world.color = (0.4, 0.4, 0.45)

    loaded = {k: 0 for k in ('objects', 'liquid', 'liquid_vdb', 'smoke', 'camera', 'image')}
    problems, images = [], []
    with_velocity = 0
    for f in frames:
        n = f['frame']
        for name in f['files']:
            path = os.path.join(a.dir, name)
            try:
                if name.endswith('.ply'):
                    verts, vels, tris = read_ply(path)
                    kind = name.split('_')[0]
                    obj = mesh_object('%s_%06d' % (kind, n), verts, vels, tris, col, grey if kind == 'objects' else water)
                    me = obj.data
                    if len(me.vertices) != len(verts) or len(me.polygons) != len(tris):
                        problems.append('%s: imported %d vertices / %d faces of %d / %d' %
                                        (name, len(me.vertices), len(me.polygons), len(verts), len(tris)))
                    if kind == 'objects':
                        if len(verts) and vels is None:
                            problems.append('%s: no velocities' % name)
                        with_velocity += vels is not None and 'velocity' in me.attributes
                        obj.is_holdout = a.objects == 'holdout'
                    show_only_on(obj, n)
                    loaded[kind] += 1
                elif name.endswith('.vdb'):
                    kind = 'liquid_vdb' if name.startswith('liquid') else 'smoke'
                    obj = volume_object('%s_%06d' % (kind, n), path, col, smoke if kind == 'smoke' else None)
                    grids = [g.name for g in obj.data.grids]
                    want = 'surface' if kind == 'liquid_vdb' else 'density'
                    if want not in grids:
                        problems.append('%s: grids %s, no %s' % (name, grids, want))
                    # The liquid's PLY is what renders; its level set stays for volume work.
                    show_only_on(obj, n, render=kind != 'liquid_vdb')
                    loaded[kind] += 1
                elif name.endswith('.json'):
                    set_camera(cam_obj, json.load(open(path)), scene, n)
                    loaded['camera'] += 1
                elif name.endswith('.png'):
                    images.append((n, path))
                    loaded['image'] += 1
            except Exception as e:  # a file that does not load: say which and why
                problems.append('%s: %s' % (name, e))
    if cam_obj.animation_data:
        for fc in cam_obj.animation_data.action.fcurves:
            for k in fc.keyframe_points:
                k.interpolation = 'CONSTANT'
    if images:
        images.sort()
        backplate(scene, cam_obj, images[0][1], images[0][0], images[-1][0] - images[0][0] + 1)
    print('blender_import_fiv: frames %d..%d of %s: %d object meshes (%d with the velocity attribute), %d liquid '
          'surfaces, %d liquid level sets, %d smoke volumes, %d camera keys, %d backplate images' %
          (first, last, a.dir, loaded['objects'], with_velocity, loaded['liquid'], loaded['liquid_vdb'],
           loaded['smoke'], loaded['camera'], loaded['image']))
    for p in problems:
        print('blender_import_fiv: PROBLEM: ' + p)
    if a.save:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(a.save))
        print('blender_import_fiv: saved ' + a.save)
    if a.render:
        os.makedirs(a.render, exist_ok=True)
        scene.render.engine = 'CYCLES'
        scene.cycles.device = 'CPU'
        scene.cycles.samples = a.samples
        scene.cycles.use_denoising = False
        scene.render.image_settings.file_format = 'PNG'
        todo = [int(x) for x in a.render_frames.split(',') if x] or list(range(first, last + 1))
        for n in todo:
            scene.frame_set(n)
            scene.render.filepath = os.path.join(os.path.abspath(a.render), 'render_%06d.png' % n)
            bpy.ops.render.render(write_still=True)
            print('blender_import_fiv: rendered frame %d -> %s' % (n, scene.render.filepath))
    return 1 if problems else 0


if __name__ == '__main__':
    argv = sys.argv[sys.argv.index('--') + 1:] if '--' in sys.argv else []
    sys.exit(main(argv))
