// A C interface to Enki (libenki) for shepherd's `enki` engine, loaded with ctypes.
//
// What it adds to pyenki: a deterministic object order and per-trial seeding. Enki's World
// keeps its objects in a std::set<PhysicalObject *>, so it steps them, collides them and draws
// their wheel noise in address order. Here every body of a world lives in one block, the goal
// first, then the robots in index order, so address order is index order. Enki draws its wheel
// noise from one global generator (Enki::random); each world keeps its own state of it, swapped
// in for its steps under a lock, so worlds in one process do not share a stream. Units are
// Enki's: cm, cm/s, rad.
//
// Robots are Enki DifferentialWheeled discs with Enki's e-puck body; the camera is Enki's
// CircularCam, evaluated at control ticks only (Enki would evaluate it every physics step;
// between ticks no one reads it). The goal is always a body of this file, but it is added to
// the Enki world only when it is solid; otherwise only the cameras draw it.

#include <enki/PhysicalEngine.h>
#include <enki/interactions/CircularCam.h>
#include <enki/robots/DifferentialWheeled.h>

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <mutex>
#include <new>
#include <vector>

namespace {

using Enki::CircularCam;
using Enki::Color;
using Enki::DifferentialWheeled;
using Enki::PhysicalObject;
using Enki::Vector;

struct Goal : public PhysicalObject {
    Goal(double radius, double height) {
        setCylindric(radius, height, -1);   // infinite mass: static
        setColor(Color(0, 0, 1));
    }
};

// An e-puck whose controller runs in the control step of the last physics step before a
// control tick, as an Enki controller in a robot's controlStep does: that step's control step
// is deferred until the new wheel speeds are set (shepherd_enki_set_speeds), so that each
// World::step still draws the wheel noise once and the new speeds move the next step.
struct Puck : public DifferentialWheeled {
    bool defer = false;
    Puck(double axle, double vmax, double noise, double radius, double height, double mass,
         const Color &color)
        : DifferentialWheeled(axle, vmax, noise) {
        setCylindric(radius, height, mass);
        setColor(color);
    }
    void controlStep(double dt) override {
        if (!defer) DifferentialWheeled::controlStep(dt);
    }
};

struct Scene {
    Enki::World world;
    char *block = nullptr;
    Goal *goal = nullptr;
    std::vector<Puck *> robots;
    std::vector<CircularCam *> cameras;     // one per shepherd
    Enki::FastRandom rng;                   // this world's state of Enki::random
    int m = 0;

    ~Scene() {
        for (auto *c : cameras) delete c;
        for (auto *r : robots) r->~Puck();
        if (goal) goal->~Goal();
        std::free(block);
    }
};

std::mutex enki_random_lock;

std::size_t aligned(std::size_t n) {
    const std::size_t a = alignof(std::max_align_t);
    return (n + a - 1) / a * a;
}

}  // namespace

extern "C" {

// Create a world. pose: (m + n) x 3 (x, y in cm, angle in rad), shepherds first.
// robot: radius, height, mass, axle, top speed, wheel noise amount (Enki's, per step);
// camera: x offset ahead of the centre, height, half field of view, pixels.
void *shepherd_enki_create(int m, int n, const double *pose, const double *robot,
                           const double *goal, int goal_solid, const double *camera,
                           unsigned long seed) {
    auto *s = new Scene();
    s->world.takeObjectOwnership = false;
    s->m = m;
    const int N = m + n;
    const std::size_t gsize = aligned(sizeof(Goal));
    const std::size_t psize = aligned(sizeof(Puck));
    s->block = static_cast<char *>(std::aligned_alloc(alignof(std::max_align_t),
                                                      gsize + psize * static_cast<std::size_t>(N)));
    s->goal = new (s->block) Goal(goal[2], goal[3]);
    s->goal->pos = Enki::Point(goal[0], goal[1]);
    if (goal_solid) s->world.addObject(s->goal);
    s->robots.reserve(N);
    for (int i = 0; i < N; ++i) {
        const Color color = i < m ? Color(0, 0.7, 0) : Color(1, 0, 0);   // e-puck green, red
        Puck *p = new (s->block + gsize + psize * i)
            Puck(robot[3], robot[4], robot[5], robot[0], robot[1], robot[2], color);
        p->pos = Enki::Point(pose[3 * i], pose[3 * i + 1]);
        p->angle = pose[3 * i + 2];
        s->robots.push_back(p);
        s->world.addObject(p);
    }
    for (int i = 0; i < m; ++i) {
        s->cameras.push_back(new CircularCam(s->robots[i], Vector(camera[0], 0.0), camera[1], 0.0,
                                             camera[2], static_cast<unsigned>(camera[3])));
    }
    s->rng.setSeed(seed);     // what World::setRandomSeed does to the global generator
    return s;
}

void shepherd_enki_destroy(void *scene) { delete static_cast<Scene *>(scene); }

// Commanded wheel speeds (cm/s), (m + n) x 2: left, right; then every robot's control step
// (wheel noise, in index order): the control step the last World::step deferred.
void shepherd_enki_set_speeds(void *scene, const double *speeds, double dt) {
    auto *s = static_cast<Scene *>(scene);
    std::lock_guard<std::mutex> hold(enki_random_lock);
    Enki::random = s->rng;
    for (std::size_t i = 0; i < s->robots.size(); ++i) {
        Puck *p = s->robots[i];
        p->leftSpeed = speeds[2 * i];
        p->rightSpeed = speeds[2 * i + 1];
        p->defer = false;
        p->controlStep(dt);
    }
    s->rng = Enki::random;
}

void shepherd_enki_set_goal(void *scene, double x, double y) {
    static_cast<Scene *>(scene)->goal->pos = Enki::Point(x, y);
}

// `steps` calls of World::step(dt): physics, then each robot's control step (wheel noise);
// defer_last: the last step leaves the robots' control step to shepherd_enki_set_speeds.
void shepherd_enki_step(void *scene, double dt, int steps, int defer_last) {
    auto *s = static_cast<Scene *>(scene);
    std::lock_guard<std::mutex> hold(enki_random_lock);
    Enki::random = s->rng;
    for (int k = 0; k < steps; ++k) {
        if (defer_last && k == steps - 1) {
            for (Puck *p : s->robots) p->defer = true;
        }
        s->world.step(dt, 1);
    }
    s->rng = Enki::random;
}

// Poses (m + n) x 3: x, y (cm), angle (rad, in (-pi, pi]).
void shepherd_enki_poses(void *scene, double *out) {
    auto *s = static_cast<Scene *>(scene);
    for (std::size_t i = 0; i < s->robots.size(); ++i) {
        out[3 * i] = s->robots[i]->pos.x;
        out[3 * i + 1] = s->robots[i]->pos.y;
        out[3 * i + 2] = s->robots[i]->angle;
    }
}

// Every shepherd's camera image. goal_only 0: every other body and the goal, as Enki draws
// them (nearest centre wins each pixel); 1: the goal alone. rgb: m x pixels x 3;
// depth2: m x pixels, squared distance of the drawn object (Enki's z-buffer; DBL_MAX if none).
void shepherd_enki_cameras(void *scene, int goal_only, double *rgb, double *depth2) {
    auto *s = static_cast<Scene *>(scene);
    const double dt = 0.0;   // CircularCam ignores it
    std::size_t o = 0;
    for (int i = 0; i < s->m; ++i) {
        CircularCam *cam = s->cameras[i];
        cam->init(dt, &s->world);
        cam->objectStep(dt, &s->world, s->goal);    // first, as in Enki's address order
        if (!goal_only) {
            for (Puck *p : s->robots) {
                if (p != s->robots[i]) cam->objectStep(dt, &s->world, p);
            }
        }
        cam->finalize(dt, &s->world);
        for (std::size_t k = 0; k < cam->image.size(); ++k, ++o) {
            rgb[3 * o] = cam->image[k].components[0];
            rgb[3 * o + 1] = cam->image[k].components[1];
            rgb[3 * o + 2] = cam->image[k].components[2];
            depth2[o] = cam->zbuffer[k];
        }
    }
}

}  // extern "C"
