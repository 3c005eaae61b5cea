# Reads an episode folder exactly as ACT's reference loader does (tonyzhaozh/act, utils.py:
# get_norm_stats and EpisodicDataset.__getitem__, the numpy part; every start_ts in turn instead
# of np.random.choice) and prints what it read, one line per item, for
# tests/training/demo_dataset_h5py_test.cc to compare with what the C++ writer wrote.
#
# usage: python3 act_reference_read.py DATASET_DIR NUM_EPISODES CAMERA_NAME
# Lines: "<item> <dtype> <shape d0xd1x...> <values...>"; floats as repr() of the float32 value
# (exact), images as hex.
import os
import sys

import h5py
import numpy as np


def emit(item, array):
    a = np.asarray(array)
    shape = "x".join(str(d) for d in a.shape) if a.shape else "scalar"
    if a.dtype == np.uint8:
        values = a.tobytes().hex()
    elif a.dtype == np.bool_:
        values = " ".join(str(bool(v)) for v in a.reshape(-1))
    else:
        values = " ".join(repr(float(v)) for v in a.reshape(-1))
    print(f"{item} {a.dtype} {shape} {values}".rstrip())


def main():
    dataset_dir, num_episodes, cam_name = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    camera_names = [cam_name]
    # get_norm_stats
    for episode_idx in range(num_episodes):
        dataset_path = os.path.join(dataset_dir, f'episode_{episode_idx}.hdf5')
        with h5py.File(dataset_path, 'r') as root:
            qpos = root['/observations/qpos'][()]
            qvel = root['/observations/qvel'][()]
            action = root['/action'][()]
        emit(f"norm_stats:{episode_idx}:qpos", qpos)
        emit(f"norm_stats:{episode_idx}:qvel", qvel)
        emit(f"norm_stats:{episode_idx}:action", action)
    # EpisodicDataset.__getitem__, every start_ts
    for episode_id in range(num_episodes):
        dataset_path = os.path.join(dataset_dir, f'episode_{episode_id}.hdf5')
        with h5py.File(dataset_path, 'r') as root:
            is_sim = root.attrs['sim']
            original_action_shape = root['/action'].shape
            episode_len = original_action_shape[0]
            print(f"sim:{episode_id} {type(is_sim).__module__}.{type(is_sim).__name__} {is_sim}")
            for start_ts in range(episode_len):
                qpos = root['/observations/qpos'][start_ts]
                qvel = root['/observations/qvel'][start_ts]
                image_dict = dict()
                for cam_name in camera_names:
                    image_dict[cam_name] = root[f'/observations/images/{cam_name}'][start_ts]
                if is_sim:
                    action = root['/action'][start_ts:]
                    action_len = episode_len - start_ts
                else:
                    action = root['/action'][max(0, start_ts - 1):]
                    action_len = episode_len - max(0, start_ts - 1)
                padded_action = np.zeros(original_action_shape, dtype=np.float32)
                padded_action[:action_len] = action
                is_pad = np.zeros(episode_len)
                is_pad[action_len:] = 1
                all_cam_images = np.stack([image_dict[c] for c in camera_names], axis=0)
                key = f"item:{episode_id}:{start_ts}"
                emit(key + ":qpos", qpos)
                emit(key + ":qvel", qvel)
                emit(key + ":images", all_cam_images)
                emit(key + ":action", action)
                emit(key + ":padded_action", padded_action)
                emit(key + ":is_pad", is_pad.astype(np.bool_))
    print("done")


if __name__ == "__main__":
    main()
