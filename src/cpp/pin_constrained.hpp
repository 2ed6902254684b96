// Pinocchio's constrained dynamics, declared only: the calls link to the
// instantiations libpinocchio exports (double, the default joint
// collection, Eigen::VectorXd arguments, std::allocator vectors), whose
// symbols the pin wheel ships.
//
// Why not the header: pinocchio/algorithm/constrained-dynamics.hpp defines
// these templates `inline`, and an explicit instantiation declaration does
// not stop GCC from instantiating an inline template again in every unit
// that calls it. That one call cost this unit 15 s and 1.1 GB of the
// compiler (measured: 21 s and 1.9 GB for a file calling constraintDynamics,
// against 6 s and 0.8 GB for the same includes alone). The declarations
// below are Pinocchio 4.1's, less `inline`; the arguments must keep exactly
// the instantiated types (a mismatch is an undefined symbol at import,
// which the kernel's tests would show at once).
#pragma once

#include <vector>

#include <pinocchio/algorithm/proximal.hpp>
#include <pinocchio/constraints.hpp>

#include "pin_model.hpp"

namespace pinocchio {

template <typename Scalar, int Options, template <typename, int> class JointCollectionTpl,
          class ConstraintModel, class ConstraintModelAllocator, class ConstraintData,
          class ConstraintDataAllocator>
void initConstraintDynamics(const ModelTpl<Scalar, Options, JointCollectionTpl> &model,
                            DataTpl<Scalar, Options, JointCollectionTpl> &data,
                            const std::vector<ConstraintModel, ConstraintModelAllocator> &models,
                            const std::vector<ConstraintData, ConstraintDataAllocator> &datas);

template <typename Scalar, int Options, template <typename, int> class JointCollectionTpl,
          typename ConfigVectorType, typename TangentVectorType1, typename TangentVectorType2,
          class ConstraintModelAllocator, class ConstraintDataAllocator>
const typename DataTpl<Scalar, Options, JointCollectionTpl>::TangentVectorType &constraintDynamics(
    const ModelTpl<Scalar, Options, JointCollectionTpl> &model,
    DataTpl<Scalar, Options, JointCollectionTpl> &data,
    const Eigen::MatrixBase<ConfigVectorType> &q, const Eigen::MatrixBase<TangentVectorType1> &v,
    const Eigen::MatrixBase<TangentVectorType2> &tau,
    const std::vector<RigidConstraintModelTpl<Scalar, Options>, ConstraintModelAllocator>
        &contact_models,
    std::vector<RigidConstraintDataTpl<Scalar, Options>, ConstraintDataAllocator> &contact_datas,
    ProximalSettingsTpl<Scalar> &settings);

}  // namespace pinocchio
