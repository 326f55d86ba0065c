// Plays glTF files in three.js, as a web page would: GLTFLoader (with the
// KHR_animation_pointer plugin and the meshopt decoder) and an
// AnimationMixer. For each file given and each animation, it sets the
// mixer to every key time of the clip and prints one JSON line (`A=B` plays A at the key times of B's clips):
//   {"file", "animation", "times": [t...],
//    "nodes": {"<node index>": {"translation": [[x,y,z]...], "rotation": [[x,y,z,w]...],
//                               "scale": [...], "weights": [[w...]...]}},
//    "properties": {"<track name>": [[value...]...]}}
// with the properties of every node the clip animates, and of every other
// object it animates through KHR_animation_pointer (materials, cameras,
// lights: three.js's own names, such as ".materials.NAME.color"),
// as three.js shows them at those times. Images are not decoded (Node.js
// has no image decoder): textures are taken out of the document before
// loading, which leaves every animation but texture transforms as it was.
import fs from 'node:fs';
import path from 'node:path';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { GLTFAnimationPointerExtension } from '@needle-tools/three-animation-pointer';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

// Node.js has no ProgressEvent, which three.js's FileLoader raises.
globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) {
    super(type);
    Object.assign(this, init);
  }
};

/** The JSON document and binary chunk of a .gltf or .glb file. */
function readGltf(file) {
  const bytes = fs.readFileSync(file);
  if (bytes.subarray(0, 4).toString() === 'glTF') {
    const jsonLength = bytes.readUInt32LE(12);
    const json = JSON.parse(bytes.subarray(20, 20 + jsonLength).toString());
    const binStart = 20 + jsonLength;
    const bin = binStart + 8 <= bytes.length ? bytes.subarray(binStart + 8, binStart + 8 + bytes.readUInt32LE(binStart)) : null;
    return { json, bin };
  }
  return { json: JSON.parse(bytes.toString()), bin: null };
}

/** The document with external buffers inlined as data: URIs (or the GLB
 * chunk) and without textures, ready for GLTFLoader.parse. */
function prepare(file) {
  const { json, bin } = readGltf(file);
  const dir = path.dirname(file);
  for (const [i, buffer] of (json.buffers ?? []).entries()) {
    let data;
    if (buffer.uri === undefined) {
      data = bin;
    } else if (!buffer.uri.startsWith('data:')) {
      data = fs.readFileSync(path.resolve(dir, decodeURIComponent(buffer.uri)));
    }
    if (data) {
      buffer.uri = `data:application/octet-stream;base64,${Buffer.from(data).toString('base64')}`;
    }
    json.buffers[i] = buffer;
  }
  const stripTextures = (value) => {
    if (Array.isArray(value)) {
      value.forEach(stripTextures);
    } else if (value && typeof value === 'object') {
      for (const key of Object.keys(value)) {
        if (/Texture$/.test(key) && value[key] && typeof value[key] === 'object' && 'index' in value[key]) {
          delete value[key];
        } else {
          stripTextures(value[key]);
        }
      }
    }
  };
  stripTextures(json.materials);
  delete json.textures;
  delete json.images;
  delete json.samplers;
  return JSON.stringify(json);
}

async function load(file) {
  const loader = new GLTFLoader();
  loader.register((parser) => new GLTFAnimationPointerExtension(parser));
  await MeshoptDecoder.ready;
  loader.setMeshoptDecoder(MeshoptDecoder);
  return new Promise((resolve, reject) => loader.parse(prepare(file), '', resolve, reject));
}

/** The object three.js made for each node index. */
function nodeObjects(gltf) {
  const objects = new Map();
  for (const [object, association] of gltf.parser.associations) {
    if (object.isObject3D && association.nodes !== undefined && !objects.has(association.nodes)) {
      objects.set(association.nodes, object);
    }
  }
  return objects;
}

/** The morph weights three.js shows for a node: its mesh's, or the first of
 * its primitives'. */
function influences(object) {
  if (object.morphTargetInfluences) return object.morphTargetInfluences;
  const child = object.children.find((c) => c.isMesh && c.morphTargetInfluences);
  return child ? child.morphTargetInfluences : null;
}

// `A=B` plays A at the key times of B's clips (the same animation index).
const keyTimes = (clip) => [...new Set(clip.tracks.flatMap((t) => [...t.times]))].sort((x, y) => x - y);
const clipTimes = async (file) => (await load(file)).animations.map(keyTimes);

// `--geometry A` prints A's mesh attributes as three.js decoded them:
// {"file", "geometry": [{attribute name: [numbers]}...]}, meshes in scene order.
const args = process.argv.slice(2);
if (args[0] === '--geometry') {
  for (const file of args.slice(1)) {
    const gltf = await load(file);
    const geometry = [];
    gltf.scene.traverse((o) => {
      if (o.isMesh) {
        geometry.push(Object.fromEntries(Object.entries(o.geometry.attributes).map(([k, a]) => [k, [...a.array]])));
      }
    });
    console.log(JSON.stringify({ file, geometry }));
  }
}

for (const arg of args[0] === '--geometry' ? [] : args) {
  const [file, timesFrom] = arg.split('=');
  const given = timesFrom ? await clipTimes(timesFrom) : null;
  const gltf = await load(file);
  const objects = nodeObjects(gltf);
  // Tracks name their target by uuid or name: a node's object, or for
  // morph weights the meshes of its primitives.
  const byUuid = new Map();
  const byName = new Map();
  for (const [index, object] of objects) {
    object.traverse((o) => {
      if (o === object || (o.isMesh && ![...objects.values()].includes(o))) {
        byUuid.set(o.uuid, index);
        if (o.name) byName.set(THREE.PropertyBinding.sanitizeNodeName(o.name), index);
      }
    });
  }
  for (const [a, clip] of gltf.animations.entries()) {
    // Tracks of texture transforms have no texture to bind to here (the
    // textures were taken out): they are left out.
    clip.tracks = clip.tracks.filter((track) => {
      try {
        const binding = THREE.PropertyBinding.create(gltf.scene, track.name);
        binding.bind();
        return true;
      } catch {
        return false;
      }
    });
    const mixer = new THREE.AnimationMixer(gltf.scene);
    const action = mixer.clipAction(clip);
    action.setLoop(THREE.LoopOnce);
    action.clampWhenFinished = true;
    action.play();
    const times = given ? given[a] : keyTimes(clip);
    const animated = new Map();
    for (const track of clip.tracks) {
      // The pointer plugin names node tracks ".nodes.NAME.property".
      const pointed = /^\.nodes\.(.+)\.(\w+)$/.exec(track.name);
      const binding = pointed
        ? { nodeName: pointed[1], propertyName: pointed[2] }
        : THREE.PropertyBinding.parseTrackName(track.name);
      const index = byUuid.get(binding.nodeName) ?? byName.get(binding.nodeName);
      if (index === undefined) continue;
      const property = { position: 'translation', quaternion: 'rotation', scale: 'scale', morphTargetInfluences: 'weights' }[binding.propertyName];
      if (!property) continue;
      if (!animated.has(index)) animated.set(index, new Set());
      animated.get(index).add(property);
    }
    const nodes = {};
    for (const [index, properties] of animated) {
      nodes[index] = Object.fromEntries([...properties].map((p) => [p, []]));
    }
    // Tracks of other objects (materials, cameras, lights, through the
    // pointer plugin), read back through a binding of their own.
    const others = [];
    for (const track of clip.tracks) {
      if (/^\.nodes\./.test(track.name)) continue;
      const binding = THREE.PropertyBinding.create(gltf.scene, track.name);
      const parsed = THREE.PropertyBinding.parseTrackName(track.name);
      if (byUuid.has(parsed.nodeName) || byName.has(parsed.nodeName)) continue;
      binding.bind();
      others.push({ name: track.name, binding, size: track.getValueSize(), values: [] });
    }
    for (const t of times) {
      mixer.setTime(t);
      for (const other of others) {
        const value = new Array(other.size).fill(0);
        other.binding.getValue(value, 0);
        other.values.push(value);
      }
      for (const [index, properties] of animated) {
        const object = objects.get(index);
        for (const p of properties) {
          const value = {
            translation: () => object.position.toArray(),
            rotation: () => object.quaternion.toArray(),
            scale: () => object.scale.toArray(),
            weights: () => [...(influences(object) ?? [])],
          }[p]();
          nodes[index][p].push(value);
        }
      }
    }
    const properties = Object.fromEntries(others.map((o) => [o.name, o.values]));
    console.log(JSON.stringify({ file, animation: a, times, nodes, properties }));
  }
}
