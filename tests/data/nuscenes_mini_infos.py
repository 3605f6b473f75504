# A small OccWorld / VAD-style nuScenes val info pickle with what real nuScenes-mini infos hold:
# boxes without a velocity (NaN), an all-zero can_bus, no attributes unless asked (argv[2] ==
# "attrs"). Two scenes of six 2 Hz keyframes; scene A drives 5 m/s, scene B 3 m/s. Box
# velocities are in the LiDAR frame (y forward). Used by tests/scenes/test_real_infos.cpp and
# tests/language/test_language_nuscenes.cpp (run by /usr/bin/python3 with numpy).
# Usage: nuscenes_mini_infos.py OUT.pkl attrs|plain
import sys, math, pickle, numpy as np
out, with_attrs = sys.argv[1], sys.argv[2] == 'attrs'
nan = float('nan')
def quat(yaw):
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
# name, per-frame LiDAR velocity (vx, vy), attribute
A = [('car', lambda i: (0.0, 8.0), 'vehicle.moving'),
     ('car', lambda i: (0.02, 0.0), 'vehicle.parked'),
     ('car', lambda i: (0.0, 0.0) if i < 3 else (0.0, 4.0), 'vehicle.stopped'),
     ('pedestrian', lambda i: (nan, nan) if i in (1, 4) else (0.9, 0.0), 'pedestrian.moving'),
     ('pedestrian', lambda i: (0.0, 0.05), 'pedestrian.sitting_lying_down'),
     ('bicycle', lambda i: (0.0, 3.0), 'cycle.with_rider'),
     ('motorcycle', lambda i: (0.0, 0.0), 'cycle.without_rider'),
     ('traffic_cone', lambda i: (0.0, 0.0), ''),
     ('bus', lambda i: (0.0, 0.1), 'vehicle.stopped')]
B = [('car', lambda i: (0.3, 6.0), 'vehicle.moving'),
     ('truck', lambda i: (nan, nan) if i == 2 else (0.0, 0.0), 'vehicle.parked')]
infos = {}
for scene, boxes, speed, heading, t0 in [('scene-0103', A, 5.0, 0.6, 1533151603547590),
                                         ('scene-0916', B, 3.0, -2.0, 1533201470448696)]:
    samples = []
    for i in range(6):
        d = speed * 0.5 * i
        s = dict(token='%s-%02d' % (scene[-4:], i), scene_name=scene, timestamp=t0 + 500000 * i,
                 ego2global_translation=np.array([411.3 + d * math.cos(heading), 1180.9 + d * math.sin(heading), 0.0]),
                 ego2global_rotation=np.array(quat(heading)),
                 lidar2ego_translation=np.array([0.985793, 0.0, 1.84019]),
                 lidar2ego_rotation=np.array([0.706749, -0.0153, 0.0173, -0.7070]),
                 gt_ego_fut_trajs=np.tile([[0.0, speed * 0.5]], (6, 1)), gt_ego_fut_masks=np.ones(6, np.float32),
                 gt_ego_fut_cmd=np.array([0, 0, 1], np.float32),
                 gt_boxes=np.array([[2.0 * k - 8, 10.0 - k, -1.0, 1.9, 4.6, 1.7, -math.pi] for k in range(len(boxes))]),
                 gt_names=np.array([b[0] for b in boxes]),
                 gt_velocity=np.array([b[1](i) for b in boxes]),
                 gt_agent_fut_trajs=np.zeros((len(boxes), 12)), gt_agent_fut_masks=np.ones((len(boxes), 6)),
                 gt_ins_tokens=np.array(['%s-inst%d' % (scene, k) for k in range(len(boxes))]),
                 num_lidar_pts=np.full(len(boxes), 12), valid_flag=np.ones(len(boxes), bool),
                 can_bus=np.zeros(18))
        if with_attrs:
            s['gt_attrs'] = np.array([b[2] for b in boxes])
        samples.append(s)
    infos[scene] = samples
pickle.dump({'infos': infos, 'metadata': {'version': 'v1.0-mini'}}, open(out, 'wb'), protocol=4)
